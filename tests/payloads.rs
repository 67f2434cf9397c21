//! `docs/payloads.md` gives clients in other languages the C layout of every iceoryx2 payload.
//! This test computes the layout from the Rust types (`offset_of!`, `size_of`, `align_of`) and
//! requires the page to contain exactly those tables; `SHIPCAST_UPDATE_DOCS=1 cargo test --test
//! payloads` rewrites them.

use std::mem::{align_of, offset_of, size_of};

use shipcast::msg::{
    self, Forecast, MAX_LIMITS, MAX_OPERATIONS, MAX_SAMPLES, NAME_BYTES, Operability,
    OperationSlot, POINT_QUANTITIES, ScanRay, ShipState, Status, WaveComponent, WaveField,
    WaveRecord, WaveSample, WaveScan,
};

struct Field {
    name: &'static str,
    c_type: &'static str,
    offset: usize,
    size: usize,
}

macro_rules! fields {
    ($t:ty; $($f:ident : $c:expr, $sz:expr);* $(;)?) => {
        vec![$(Field { name: stringify!($f), c_type: $c, offset: offset_of!($t, $f), size: $sz }),*]
    };
}

fn table(type_name: &str, size: usize, align: usize, fields: &[Field]) -> String {
    let mut s = format!(
        "### `{type_name}` — {size} bytes, alignment {align}\n\n| offset | C type | field | bytes |\n| ---: | --- | --- | ---: |\n"
    );
    let mut end = 0;
    for f in fields {
        assert!(
            f.offset >= end,
            "{type_name}.{}: fields out of order",
            f.name
        );
        end = f.offset + f.size;
        s.push_str(&format!(
            "| {} | `{}` | `{}` | {} |\n",
            f.offset, f.c_type, f.name, f.size
        ));
    }
    assert_eq!(end, size, "{type_name}: padding at the end");
    s
}

/// [`table`] of the payload type `T`.
fn table_of<T>(type_name: &str, fields: &[Field]) -> String {
    table(type_name, size_of::<T>(), align_of::<T>(), fields)
}

fn tables() -> String {
    let d = 8;
    let ship = fields!(ShipState;
        version: "uint32_t", 4; validity: "uint32_t", 4; seq: "uint64_t", d; t: "double", d;
        x: "double", d; y: "double", d; z: "double", d; roll: "double", d; pitch: "double", d;
        yaw: "double", d; u: "double", d; v: "double", d; w: "double", d; p: "double", d;
        q: "double", d; r: "double", d; rudder: "double", d);
    let comp = fields!(WaveComponent;
        amplitude: "double", d; omega: "double", d; k: "double", d; direction: "double", d;
        phase: "double", d);
    let wave = fields!(WaveField;
        version: "uint32_t", 4; depth_kind: "uint32_t", 4; seq: "uint64_t", d; t: "double", d;
        depth_h: "double", d; hs: "double", d; tp: "double", d; heading: "double", d;
        count: "uint32_t", 4; reserved: "uint32_t", 4;
        components: "WaveComponent[512]", 512 * size_of::<WaveComponent>());
    let fc = fields!(Forecast;
        version: "uint32_t", 4; quality: "uint32_t", 4; seq: "uint64_t", d; t: "double", d;
        dt: "double", d; horizon: "uint32_t", 4; members: "uint32_t", 4; outputs: "uint32_t", 4;
        warmup_remaining: "uint32_t", 4; valid_steps: "uint32_t", 4; reserved: "uint32_t", 4;
        model_id: "uint8_t[16]", 16; nowcast_mean: "double[6]", 48; nowcast_std: "double[6]", 48;
        mean: "double[6][256]", 6 * 256 * d; std: "double[6][256]", 6 * 256 * d);
    let st = fields!(Status;
        version: "uint32_t", 4; quality: "uint32_t", 4; seq: "uint64_t", d; t: "double", d;
        ticks: "uint64_t", d; forecasts: "uint64_t", d; late_ticks: "uint64_t", d;
        resyncs: "uint64_t", d; dead_nodes: "uint64_t", d; ship_state_age: "double", d;
        wave_field_age: "double", d; ship_state_accepted: "uint64_t", d;
        wave_field_accepted: "uint64_t", d; ship_state_rejected: "uint64_t[10]", 80;
        wave_field_rejected: "uint64_t[10]", 80; tick_compute: "double", d;
        tick_compute_p99: "double", d; recorder: "uint32_t", 4; members: "uint32_t", 4;
        recorded: "uint64_t", d; record_dropped: "uint64_t", d; record_files: "uint64_t", d;
        wave_record_accepted: "uint64_t", d; wave_record_rejected: "uint64_t[10]", 80;
        reconstructions: "uint64_t", d; reconstruction_failures: "uint64_t", d;
        reconstruction_compute: "double", d; tick_failures: "uint64_t", d;
        forecasts_withheld: "uint64_t", d; ship_state_pose_invalid: "uint64_t", d;
        record_errors: "uint64_t", d; wave_scan_accepted: "uint64_t", d;
        wave_scan_rejected: "uint64_t[10]", 80; operability_withheld: "uint64_t", d;
        ticks_caught_up: "uint64_t", d; outputs: "uint32_t", 4; verify_leads: "uint32_t", 4;
        verify_scored: "uint64_t", d; verify_window_s: "double", d;
        nowcast_skill: "double[6]", 48; envelope_known: "uint32_t", 4;
        envelope_outside: "uint32_t", 4; envelope_value: "double[7]", 56;
        envelope_outside_by: "double[7]", 56; verify_count: "float[6][257]", 6 * 257 * 4;
        verify_skill: "float[6][257]", 6 * 257 * 4; verify_rmse: "float[6][257]", 6 * 257 * 4;
        verify_within_1sigma: "float[6][257]", 6 * 257 * 4;
        verify_within_2sigma: "float[6][257]", 6 * 257 * 4;
        sigma_scale: "float[6][257]", 6 * 257 * 4; rollout_members: "uint32_t", 4;
        rollout_horizon: "uint32_t", 4; ticks_shed: "uint64_t", d; demand: "double", d);
    let sample =
        fields!(WaveSample; t: "double", d; x: "double", d; y: "double", d; eta: "double", d);
    let record = fields!(WaveRecord;
        version: "uint32_t", 4; count: "uint32_t", 4; seq: "uint64_t", d; t: "double", d;
        samples: "WaveSample[64]", 64 * size_of::<WaveSample>());
    let ray = fields!(ScanRay;
        t: "double", d; bearing: "double", d; azimuth: "double", d; x: "double", d;
        y: "double", d);
    assert_eq!(
        (msg::MAX_SCAN_RAYS, msg::MAX_SCAN_VALUES),
        (128, 16384),
        "the C types below"
    );
    let scan = fields!(WaveScan;
        version: "uint32_t", 4; kind: "uint32_t", 4; seq: "uint64_t", d; t: "double", d;
        rotation: "uint64_t", d; height_m: "double", d; range_min_m: "double", d;
        range_cell_m: "double", d; first_ray: "uint32_t", 4; rotation_rays: "uint32_t", 4;
        ray_count: "uint32_t", 4; cell_count: "uint32_t", 4;
        rays: "ScanRay[128]", 128 * size_of::<ScanRay>(); values: "float[16384]", 16384 * 4);
    let (l, n, q) = (MAX_LIMITS, MAX_SAMPLES, POINT_QUANTITIES);
    assert_eq!(
        (l, n, q, NAME_BYTES, MAX_OPERATIONS),
        (6, 257, 4, 32, 6),
        "the C types below"
    );
    let slot = fields!(OperationSlot;
        window_s: "double", d; probability_required: "double", d; quiet_now: "double", d;
        next_start: "double", d; next_end: "double", d; next_probability: "double", d;
        offset: "double[3]", 3 * d; limit_value: "double[6]", l * d;
        name: "char[32]", NAME_BYTES; point: "char[32]", NAME_BYTES;
        go_now: "uint32_t", 4; has_next: "uint32_t", 4; window: "uint32_t", 4;
        starts: "uint32_t", 4; limits: "uint32_t", 4; reserved: "uint32_t", 4;
        limit_quantity: "uint32_t[6]", l * 4; limit_measure: "uint32_t[6]", l * 4;
        quiet: "double[257]", n * d; exceed: "float[6][257]", l * n * 4;
        motion_mean: "float[4][257]", q * n * 4; motion_std: "float[4][257]", q * n * 4);
    let op = fields!(Operability;
        version: "uint32_t", 4; quality: "uint32_t", 4; seq: "uint64_t", d; t: "double", d;
        dt: "double", d; samples: "uint32_t", 4; members: "uint32_t", 4;
        operations: "uint32_t", 4; reserved: "uint32_t", 4; model_id: "uint8_t[16]", 16;
        slots: "OperationSlot[6]", MAX_OPERATIONS * size_of::<OperationSlot>());
    [
        table_of::<ShipState>("shipcast::ShipState.v1", &ship),
        table_of::<WaveComponent>("shipcast::WaveComponent.v1", &comp),
        table_of::<WaveField>("shipcast::WaveField.v1", &wave),
        table_of::<Forecast>("shipcast::Forecast.v1", &fc),
        table_of::<Status>("shipcast::Status.v6", &st),
        table_of::<OperationSlot>("shipcast::OperationSlot", &slot),
        table_of::<Operability>("shipcast::Operability.v1", &op),
        table_of::<WaveSample>("shipcast::WaveSample.v1", &sample),
        table_of::<WaveRecord>("shipcast::WaveRecord.v1", &record),
        table_of::<ScanRay>("shipcast::ScanRay.v1", &ray),
        table_of::<WaveScan>("shipcast::WaveScan.v1", &scan),
    ]
    .join("\n")
}

const BEGIN: &str = "<!-- layout tables: generated by tests/payloads.rs -->\n";
const END: &str = "<!-- end of layout tables -->\n";

#[test]
fn the_payload_page_gives_the_real_layout() {
    let path = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("docs/payloads.md");
    let page = std::fs::read_to_string(&path).unwrap();
    let (head, rest) = page.split_once(BEGIN).expect("begin marker missing");
    let (_, tail) = rest.split_once(END).expect("end marker missing");
    let want = format!("{head}{BEGIN}{}{END}{tail}", tables());
    if std::env::var_os("SHIPCAST_UPDATE_DOCS").is_some() {
        std::fs::write(&path, &want).unwrap();
    }
    assert_eq!(
        page, want,
        "docs/payloads.md is out of date: SHIPCAST_UPDATE_DOCS=1 cargo test --test payloads"
    );
}
