//! Issue 12: no forecast depends on when the daemon started. The daemon's tick started
//! mid-turn (turning-circle model) or mid-voyage (course-keeping model) must score, after its
//! warm-up, within 10 % of a tick started at the voyage's beginning, on the same forecasts.

use std::path::Path;

use shipcast::daemon::tick::{HorizonFrame, Model, TickSettings};
use shipcast::horizon::{self, Acc, HorizonOptions, HorizonReport};
use shipcast::msg::ShipStateJson;
use shipcast::vessel::scenario::Scenario;

fn states(run: &shipcast::vessel::sim::Run) -> Vec<ShipStateJson> {
    shipcast::voyage::ship_states_json(run)
}

/// Mean squared error summed over the leads, per DoF.
fn mse(scores: &[Vec<Acc>]) -> Vec<f64> {
    scores
        .iter()
        .map(|row| row.iter().map(Acc::mse).sum::<f64>() / row.len() as f64)
        .collect()
}

fn start_independence(
    model_dir: &str,
    scenario: &str,
    late_start_s: f64,
    warmup_s: f64,
    frame: HorizonFrame,
) {
    let model = Model::load(&Path::new(env!("CARGO_MANIFEST_DIR")).join(model_dir)).unwrap();
    let mut sc = Scenario::builtin(scenario).unwrap();
    sc.config.duration = late_start_s + warmup_s + 60.0;
    let run = sc.run(9001, 0).unwrap();
    let st = states(&run);
    let settings = TickSettings {
        members: 1,
        horizon: 40,
        seed: 3,
        // The deterministic network: with MC dropout the members' masks at a given data time
        // depend on how many ticks their generators have run (a seeded stream, by design), and
        // four members' sampling noise would hide what is tested here — the frame and the
        // LSTM state.
        monte_carlo: false,
        warmup_ticks: (warmup_s / 0.5) as u64,
        ship_state_max_age: 1.0,
        wave_field_max_age: 0.0,
        frame,
        rollout_masks: shipcast::model::ensemble::RolloutMasks::PerStep,
        verification: shipcast::daemon::verify::VerifySettings::off(),
    };
    let opts = HorizonOptions {
        settings,
        warmup_s,
        score_every: 4,
        baselines: false,
        keep_z: false,
    };
    // Both scored from the late start plus the warm-up.
    let from = late_start_s + warmup_s;
    let mut early = HorizonReport::new(&model, &opts);
    horizon::add_voyage(&mut early, &model, &opts, &st, &run.field, Some(from)).unwrap();
    let k = st.iter().position(|s| s.t >= late_start_s).unwrap();
    let mut late = HorizonReport::new(&model, &opts);
    horizon::add_voyage(&mut late, &model, &opts, &st[k..], &run.field, Some(from)).unwrap();
    assert_eq!(early.forecasts, late.forecasts);
    assert!(early.forecasts >= 5, "{}", early.forecasts);
    let (a, b) = (mse(&early.main), mse(&late.main));
    for d in 0..a.len() {
        let rel = (b[d] - a[d]).abs() / a[d];
        assert!(
            rel <= 0.10,
            "{model_dir} ({}): {}: MSE started at 0 s {:.4e}, at {late_start_s} s {:.4e} ({:.1} %)",
            frame.as_str(),
            model.meta.dof_names[d],
            a[d],
            b[d],
            100.0 * rel
        );
    }
}

#[test]
fn a_tick_started_mid_turn_scores_like_one_started_at_the_turn() {
    // The rudder is put over at t = 0: 40 s in, the ship is well into the turn.
    // The turning model forgets its start-up state in 102–146 s (docs/serve.md): 150 s.
    for frame in [HorizonFrame::MeanMotion, HorizonFrame::ClosedLoop] {
        start_independence(
            "config/models/turning-circle",
            "turning-circle",
            40.0,
            150.0,
            frame,
        );
    }
}

#[test]
fn a_tick_started_mid_voyage_scores_like_one_started_at_the_beginning() {
    for frame in [HorizonFrame::MeanMotion, HorizonFrame::ClosedLoop] {
        start_independence(
            "config/models/course-keeping",
            "course-keeping",
            50.0,
            90.0,
            frame,
        );
    }
}

/// With a reconstructed input field the harness waits for the first reconstruction, as the
/// daemon does: no wave records, no field, and a tick to be scored says so instead of scoring
/// forecasts made without waves.
#[test]
fn a_reconstructed_input_without_records_refuses_to_score() {
    let model =
        Model::load(&Path::new(env!("CARGO_MANIFEST_DIR")).join("config/models/course-keeping"))
            .unwrap();
    let mut sc = Scenario::builtin("course-keeping").unwrap();
    sc.config.duration = 40.0;
    let run = sc.run(9002, 0).unwrap();
    let st = states(&run);
    let opts = HorizonOptions {
        settings: TickSettings {
            members: 1,
            horizon: 10,
            seed: 0,
            monte_carlo: false,
            warmup_ticks: 0,
            ship_state_max_age: 1.0,
            wave_field_max_age: 0.0,
            frame: HorizonFrame::ClosedLoop,
            rollout_masks: shipcast::model::ensemble::RolloutMasks::Held,
            verification: shipcast::daemon::verify::VerifySettings::off(),
        },
        warmup_s: 0.0,
        score_every: 4,
        baselines: false,
        keep_z: false,
    };
    let section = shipcast::daemon::config::ReconstructionSection {
        enabled: true,
        ..Default::default()
    };
    let input = horizon::Source::Sensor(horizon::reconstructed::Input {
        section: &section,
        records: &[],
    });
    let mut rep = HorizonReport::new(&model, &opts);
    let e = horizon::add_voyage_with(
        &mut rep,
        &model,
        &opts,
        &st,
        &run.field,
        Some(&input),
        Some(10.0),
    )
    .unwrap_err();
    assert!(e.to_string().contains("no reconstructed field"), "{e}");
    assert_eq!(rep.forecasts, 0);
    // The true field scores the same voyage.
    let mut rep = HorizonReport::new(&model, &opts);
    horizon::add_voyage_with(&mut rep, &model, &opts, &st, &run.field, None, Some(10.0)).unwrap();
    assert!(rep.forecasts > 0);
}
