"""Builds the production-size PyTorch oracle for shipcast's forecast (tests/data/parity/mc.*).

The paper's network (3 x 250 LSTM, 27 inputs, 6 outputs, dropout 0.1 after every layer) with
shipcast's weights (`Weights::init(spec, seed)`) and shipcast's own dropout masks: step 1 runs
the Rust exporter (`cargo test --test parity -- --ignored export_for_torch`), which writes the
meta, the weights and the masks drawn from shipcast's generators into a scratch directory.
Step 2 computes, in float64 with torch's own nn.LSTM / nn.Linear / MSE / autograd / Adam:

- the MC ensemble: `members` members from the zero state over `warm + horizon` steps, layer 1
  common to all members, the exported masks after every layer (per step, layer, member): the
  members' outputs, their mean and population std per step; and the deterministic outputs;
- training: one epoch of `runs / batch` Adam steps on a random batch (masks time-major as
  shipcast's loop draws them): the first batch's loss and gradients (a strided sample of the
  big tensors and every tensor's 2-norm), the parameters' updates after the first Adam step
  and after the epoch, and the epoch's loss.

It commits only what the Rust test cannot regenerate: inputs, torch's outputs, the masks as
keep-bits (so the test checks that shipcast still draws them) and a sample of the weights
(so it checks that `Weights::init` still gives them). See tests/parity.rs.

Usage (from the repo root, torch in a venv outside the repo):
    /root/.cache/shipcast-parity/venv/bin/python scripts/torch_parity/make_mc_fixture.py
"""

import argparse
import json
import os
import pathlib
import subprocess
import tempfile

import torch
from safetensors.torch import load_file, save_file

DT = torch.float64


def export(scratch):
    env = dict(os.environ, SHIPCAST_PARITY_EXPORT=str(scratch))
    subprocess.run(
        ["cargo", "test", "--test", "parity", "--", "--ignored", "--exact", "export_for_torch"],
        check=True,
        env=env,
    )
    meta = json.loads((scratch / "mc.json").read_text())
    return meta, load_file(str(scratch / "weights.safetensors")), load_file(str(scratch / "masks.safetensors"))


class Net(torch.nn.Module):
    """One single-layer nn.LSTM per layer (so masks go between layers and after the last)."""

    def __init__(self, spec, w, dt=DT):
        super().__init__()
        k_in, hid, layers, out = spec["input"], spec["hidden"], spec["layers"], spec["outputs"]
        self.lstm = torch.nn.ModuleList(
            [torch.nn.LSTM(k_in if k == 0 else hid, hid, batch_first=True, dtype=dt) for k in range(layers)]
        )
        self.head = torch.nn.Linear(hid, out, dtype=dt)
        with torch.no_grad():
            for k, l in enumerate(self.lstm):
                for part in ("weight_ih", "weight_hh", "bias_ih", "bias_hh"):
                    getattr(l, f"{part}_l0").copy_(w[f"lstm.{part}_l{k}"].to(dt))
            self.head.weight.copy_(w["head.weight"].to(dt))
            self.head.bias.copy_(w["head.bias"].to(dt))

    def named(self):
        """Parameters under shipcast's names, in its order."""
        out = []
        for k, l in enumerate(self.lstm):
            for part in ("weight_ih", "weight_hh", "bias_ih", "bias_hh"):
                out.append((f"lstm.{part}_l{k}", getattr(l, f"{part}_l0")))
        out += [("head.weight", self.head.weight), ("head.bias", self.head.bias)]
        return out

    def forward(self, x, masks):
        """x [B, T, in]; masks: per layer [B, T, H] factors or None; layer 1's batch may be 1
        (common to the members) and is broadcast to the masks' batch."""
        inp = x
        for k, l in enumerate(self.lstm):
            h, _ = l(inp)
            if masks is not None:
                h = h.expand(masks[k].shape[0], -1, -1) * masks[k]
            inp = h
        return self.head(inp)


def sample(meta, v):
    v = v.detach().reshape(-1)
    stride = meta["sample_stride"] if v.numel() > meta["sample_above"] else 1
    return v[::stride].contiguous()


def training(meta, spec, w, masks, tx, ty, dt):
    """One epoch of `runs / batch` Adam steps in dtype `dt`: the first batch's loss and
    gradients, every parameter's update after the first step, the epoch's loss (mean over
    runs) and every parameter's update after the epoch."""
    b, t, runs, hid = meta["batch"], meta["train_steps"], meta["runs"], spec["hidden"]
    net = Net(spec, w, dt)
    tm = masks.to(dt)
    init = {name: p.detach().clone() for name, p in net.named()}
    opt = torch.optim.Adam(net.parameters(), lr=meta["learning_rate"], betas=(0.9, 0.999), eps=1e-8)
    total, loss0, grads = 0.0, None, None
    for j in range(runs // b):
        xb, yb = tx[j * b : (j + 1) * b].to(dt), ty[j * b : (j + 1) * b].to(dt)
        mk = [tm[j, k].reshape(t, b, hid).permute(1, 0, 2) for k in range(spec["layers"])]
        opt.zero_grad()
        loss = torch.nn.functional.mse_loss(net(xb, mk), yb)
        loss.backward()
        if j == 0:
            loss0 = loss.item()
            grads = {name: p.grad.detach().clone() for name, p in net.named()}
        opt.step()
        if j == 0:
            first = {name: p.detach() - init[name] for name, p in net.named()}
        total += loss.item() * b
    updates = {name: p.detach() - init[name] for name, p in net.named()}
    return loss0, grads, first, total / runs, updates


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--out", default="tests/data/parity")
    args = ap.parse_args()
    out = pathlib.Path(args.out)
    with tempfile.TemporaryDirectory() as d:
        meta, w, masks = export(pathlib.Path(d))
    spec = meta["spec"]
    hid, layers, n = spec["hidden"], spec["layers"], meta["members"]
    steps = meta["warm"] + meta["horizon"]
    scale = masks["ensemble_masks"].max().item()
    net = Net(spec, w)
    fx = {}

    # The ensemble: x [1, S, K]; masks [S, L, N, H] -> per layer [N, S, H].
    gen = torch.Generator().manual_seed(meta["seed"] % 2**63)
    x = torch.randn(steps, spec["input"], generator=gen)
    em = masks["ensemble_masks"].to(DT)
    per_layer = [em[:, k].permute(1, 0, 2) for k in range(layers)]
    with torch.no_grad():
        y = net(x.to(DT)[None], per_layer)  # [N, S, O]
        det = net(x.to(DT)[None], None)[0]  # [S, O]
    members = y.permute(1, 0, 2).contiguous()  # [S, N, O]
    fx["ensemble_x"] = x.contiguous()
    fx["members"] = members
    fx["mean"] = members.mean(dim=1).contiguous()
    fx["std"] = members.std(dim=1, unbiased=False).contiguous()
    fx["deterministic"] = det.contiguous()
    fx["ensemble_masks"] = (masks["ensemble_masks"] != 0).to(torch.uint8).contiguous()

    # Training: runs x [R, T, K], y [R, T, O]; masks [batches, L, T*B, H] time-major.
    b, t, runs = meta["batch"], meta["train_steps"], meta["runs"]
    tx = torch.randn(runs, t, spec["input"], generator=gen)
    ty = 0.5 * torch.randn(runs, t, spec["outputs"], generator=gen)
    fx["train_x"], fx["train_y"] = tx.contiguous(), ty.contiguous()
    fx["training_masks"] = (masks["training_masks"] != 0).to(torch.uint8).contiguous()
    loss0, grads, first, epoch, updates = training(meta, spec, w, masks["training_masks"], tx, ty, DT)
    fx["loss_batch0"] = torch.tensor([loss0], dtype=DT)
    fx["grad_norms"] = torch.stack([g.norm() for g in grads.values()])
    for name, g in grads.items():
        fx[f"grad_sample/{name}"] = sample(meta, g).float()
    fx["epoch_loss"] = torch.tensor([epoch], dtype=DT)
    for name, u in updates.items():
        fx[f"first_update_sample/{name}"] = sample(meta, first[name])
        fx[f"update_sample/{name}"] = sample(meta, u)
        fx[f"weights_sample/{name}"] = sample(meta, w[name])
    # For comparison only (not committed): the same training in torch's float32 against its
    # float64, normwise as tests/parity.rs measures shipcast.
    _, g32, f32, _, u32 = training(meta, spec, w, masks["training_masks"], tx, ty, torch.float32)
    rel = lambda a, b: ((a.to(DT) - b).abs().max() / b.abs().max()).item()
    print("torch float32 vs float64, worst normwise relative: gradients",
          max(rel(g32[k], grads[k]) for k in grads), "first update",
          max(rel(f32[k], first[k]) for k in first), "epoch's updates", max(rel(u32[k], updates[k]) for k in updates),
          "parameters", max(rel(w[k].to(DT) + u32[k].to(DT), w[k].to(DT) + updates[k]) for k in updates))

    out.mkdir(parents=True, exist_ok=True)
    save_file({k: v.contiguous() for k, v in fx.items()}, str(out / "mc.safetensors"))
    (out / "mc.json").write_text(json.dumps(meta, indent=2) + "\n")
    print(
        "wrote", out / "mc.safetensors", f"({(out / 'mc.safetensors').stat().st_size} bytes);",
        "mask scale", scale, "loss", fx["loss_batch0"].item(), "epoch", fx["epoch_loss"].item(),
        "std range", fx["std"].min().item(), fx["std"].max().item(),
    )


if __name__ == "__main__":
    main()
