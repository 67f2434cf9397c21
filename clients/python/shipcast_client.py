#!/usr/bin/env python3
"""shipcast's example client: receive the daemon's forecasts over iceoryx2 shared memory.

`shipcast serve` publishes one ``Forecast``, its ``Operability`` answers and one ``Status`` per
tick (every 0.5 s of data time) on the iceoryx2 services ``<prefix>forecast``,
``<prefix>operability`` and ``<prefix>status``. This module opens
them exactly as the daemon does (same payload type names, sizes and alignments, same service
settings; iceoryx2 refuses a service opened with others) and hands every sample to Python as a
copy of the C payload, or as a dict shaped like the recordings' ``/forecast`` JSON
(``crates/msg/schemas/forecast.schema.json``).

It is written to be read: an autonomy stack can import ``ShipcastClient`` (or copy this file)
and take what it needs. The C layout is ``docs/payloads.md``; the Rust types are
``crates/msg/src/forecast.rs`` and ``status.rs``; the service settings are ``crates/msg/src/service.rs``.

Run as a program::

    python3 shipcast_client.py                      # one line per forecast, until Ctrl-C
    python3 shipcast_client.py --json --count 10    # ten JSON lines, then exit 0
    python3 shipcast_client.py --operability        # go/no-go and next window per operation
    python3 shipcast_client.py --scans --count 5    # a wave radar's /wave_scan sectors (an input)
    python3 shipcast_client.py --layout             # the payload layouts this file uses

Exit status: 0 when ``--count`` forecasts (or answers, with ``--operability``) arrived (or on Ctrl-C / SIGTERM), 1 on ``--timeout``
without them, 2 on a usage or iceoryx2 error.
"""

from __future__ import annotations

import argparse
import ctypes
import json
import sys
import time
from dataclasses import dataclass, field
from typing import Iterator, Optional, Union

import iceoryx2 as iox2

# ---------------------------------------------------------------------------------------------
# Payloads: ctypes mirrors of the Rust #[repr(C)] types (crates/msg/src/forecast.rs, status.rs).
# iceoryx2 matches a service's payload by type name, size and alignment only; the type name
# carries the version, so a layout change on the Rust side comes with a new name.
# ---------------------------------------------------------------------------------------------

FORECAST_VERSION = 1
STATUS_VERSION = 6
FORECAST_DOFS = 6
MAX_HORIZON = 256
REJECT_REASON_COUNT = 10
WAVE_SCAN_VERSION = 1
MAX_SCAN_RAYS = 128
MAX_SCAN_VALUES = 16384
#: ``WaveScan.kind``, by value.
SCAN_KINDS = ("elevation", "tilt")

#: Bits of ``Forecast.quality`` by name, in bit order. Zero is a good forecast.
QUALITY_FLAGS = (
    ("warming_up", 1 << 0),
    ("stale_ship_state", 1 << 1),
    ("stale_wave_field", 1 << 2),
    ("degraded", 1 << 3),
    ("outside_prediction_zone", 1 << 4),
    ("uncalibrated_sigma", 1 << 5),
    ("outside_envelope", 1 << 6),
    ("live_skill_low", 1 << 7),
    ("sigma_adapted", 1 << 8),
    ("load_shed", 1 << 9),
)

#: ``Status`` verification series: the nowcast and every horizon step.
VERIFY_LEADS = 257
#: ``Status`` envelope quantities, by index, with their units.
ENVELOPE_QUANTITIES = (
    ("speed", "m/s"),
    ("wave_direction", "deg"),
    ("hs", "m"),
    ("mean_period", "s"),
    ("spreading", "deg"),
    ("probe_rms", "1"),
    ("encounter_period", "s"),
)

#: ``Status`` rejection counters, by index.
REJECT_REASONS = (
    "not_finite",
    "unknown_version",
    "seq_repeated",
    "seq_backwards",
    "time_outlier",
    "no_components",
    "too_many_components",
    "invalid",
    "out_of_range",
    "implausible",
)

#: ``Status.recorder``, by value.
RECORDER_STATES = ("off", "ok", "failed")

#: ``Forecast.outputs``: 0 course-keeping (last DoF yaw), 1 turning (last DoF yaw rate).
OUTPUTS_COURSE_KEEPING = 0
OUTPUTS_TURNING = 1


def dof_names(outputs: int) -> list[str]:
    """The DoF names of a forecast, in payload order."""
    last = "yaw_rate" if outputs == OUTPUTS_TURNING else "yaw"
    return ["u", "v", "heave", "roll", "pitch", last]


def dof_units(outputs: int) -> list[str]:
    """The SI units of :func:`dof_names`."""
    last = "rad/s" if outputs == OUTPUTS_TURNING else "rad"
    return ["m/s", "m/s", "m", "rad", "rad", last]


def quality_names(bits: int) -> list[str]:
    """The names of the quality flags set in ``bits``."""
    return [name for name, bit in QUALITY_FLAGS if bits & bit]


class Forecast(ctypes.Structure):
    """``shipcast::Forecast.v1``: one tick's forecast, 24 744 bytes, alignment 8.

    ``mean[d][h - 1]`` and ``std[d][h - 1]`` are DoF ``d`` at data time ``t + h * dt``,
    ``h = 1..horizon``; slots past ``horizon`` are zero. SI units, radians.
    """

    _fields_ = [
        ("version", ctypes.c_uint32),
        ("quality", ctypes.c_uint32),
        ("seq", ctypes.c_uint64),
        ("t", ctypes.c_double),
        ("dt", ctypes.c_double),
        ("horizon", ctypes.c_uint32),
        ("members", ctypes.c_uint32),
        ("outputs", ctypes.c_uint32),
        ("warmup_remaining", ctypes.c_uint32),
        ("valid_steps", ctypes.c_uint32),
        ("reserved", ctypes.c_uint32),
        ("model_id", ctypes.c_uint8 * 16),
        ("nowcast_mean", ctypes.c_double * FORECAST_DOFS),
        ("nowcast_std", ctypes.c_double * FORECAST_DOFS),
        ("mean", (ctypes.c_double * MAX_HORIZON) * FORECAST_DOFS),
        ("std", (ctypes.c_double * MAX_HORIZON) * FORECAST_DOFS),
    ]

    @staticmethod
    def type_name() -> str:
        """The iceoryx2 type name the Rust side registers (``#[type_name(...)]``)."""
        return "shipcast::Forecast.v1"


class Status(ctypes.Structure):
    """``shipcast::Status.v6``: the daemon's health after a tick, 37 776 bytes, alignment 8.

    Ages are seconds of data time since the latest accepted input (NaN before the first);
    compute times are seconds of wall time. From ``outputs`` on: the live verification
    (``verify_leads`` 0: off) and the envelope check (``docs/verification.md``); NaN is unknown.
    """

    _fields_ = [
        ("version", ctypes.c_uint32),
        ("quality", ctypes.c_uint32),
        ("seq", ctypes.c_uint64),
        ("t", ctypes.c_double),
        ("ticks", ctypes.c_uint64),
        ("forecasts", ctypes.c_uint64),
        ("late_ticks", ctypes.c_uint64),
        ("resyncs", ctypes.c_uint64),
        ("dead_nodes", ctypes.c_uint64),
        ("ship_state_age", ctypes.c_double),
        ("wave_field_age", ctypes.c_double),
        ("ship_state_accepted", ctypes.c_uint64),
        ("wave_field_accepted", ctypes.c_uint64),
        ("ship_state_rejected", ctypes.c_uint64 * REJECT_REASON_COUNT),
        ("wave_field_rejected", ctypes.c_uint64 * REJECT_REASON_COUNT),
        ("tick_compute", ctypes.c_double),
        ("tick_compute_p99", ctypes.c_double),
        ("recorder", ctypes.c_uint32),
        ("members", ctypes.c_uint32),
        ("recorded", ctypes.c_uint64),
        ("record_dropped", ctypes.c_uint64),
        ("record_files", ctypes.c_uint64),
        ("wave_record_accepted", ctypes.c_uint64),
        ("wave_record_rejected", ctypes.c_uint64 * REJECT_REASON_COUNT),
        ("reconstructions", ctypes.c_uint64),
        ("reconstruction_failures", ctypes.c_uint64),
        ("reconstruction_compute", ctypes.c_double),
        ("tick_failures", ctypes.c_uint64),
        ("forecasts_withheld", ctypes.c_uint64),
        ("ship_state_pose_invalid", ctypes.c_uint64),
        ("record_errors", ctypes.c_uint64),
        ("wave_scan_accepted", ctypes.c_uint64),
        ("wave_scan_rejected", ctypes.c_uint64 * REJECT_REASON_COUNT),
        ("operability_withheld", ctypes.c_uint64),
        ("ticks_caught_up", ctypes.c_uint64),
        ("outputs", ctypes.c_uint32),
        ("verify_leads", ctypes.c_uint32),
        ("verify_scored", ctypes.c_uint64),
        ("verify_window_s", ctypes.c_double),
        ("nowcast_skill", ctypes.c_double * 6),
        ("envelope_known", ctypes.c_uint32),
        ("envelope_outside", ctypes.c_uint32),
        ("envelope_value", ctypes.c_double * 7),
        ("envelope_outside_by", ctypes.c_double * 7),
        ("verify_count", (ctypes.c_float * VERIFY_LEADS) * 6),
        ("verify_skill", (ctypes.c_float * VERIFY_LEADS) * 6),
        ("verify_rmse", (ctypes.c_float * VERIFY_LEADS) * 6),
        ("verify_within_1sigma", (ctypes.c_float * VERIFY_LEADS) * 6),
        ("verify_within_2sigma", (ctypes.c_float * VERIFY_LEADS) * 6),
        ("sigma_scale", (ctypes.c_float * VERIFY_LEADS) * 6),
        ("rollout_members", ctypes.c_uint32),
        ("rollout_horizon", ctypes.c_uint32),
        ("ticks_shed", ctypes.c_uint64),
        ("demand", ctypes.c_double),
    ]

    @staticmethod
    def type_name() -> str:
        """The iceoryx2 type name the Rust side registers (``#[type_name(...)]``)."""
        return "shipcast::Status.v6"


# /operability (crates/msg/src/operability.rs): per operation go/no-go, the quiet probability per
# window start, each limit's exceedance, the next quiet window, the point's motion.
MAX_OPERATIONS = 6
MAX_LIMITS = 6
MAX_SAMPLES = MAX_HORIZON + 1
NAME_BYTES = 32
POINT_QUANTITIES = 4

#: Quantities at a point and their units, by code (``limit_quantity``); the first
#: ``POINT_QUANTITIES`` are the point's motion (``motion_mean`` / ``motion_std``).
QUANTITIES = (
    ("vertical_displacement", "m"),
    ("vertical_velocity", "m/s"),
    ("vertical_acceleration", "g"),
    ("lateral_acceleration", "g"),
    ("roll", "deg"),
    ("pitch", "deg"),
    ("inclination", "deg"),
)
#: ``limit_measure`` by code.
MEASURES = ("amplitude", "rms")


class OperationSlot(ctypes.Structure):
    """One operation's answer in an ``Operability`` (16 704 bytes, alignment 8).

    Sample ``i`` is lead ``i * dt``; ``quiet[s]`` (``s < starts``) the probability that every
    limit holds over samples ``s..s + window``; ``exceed[l]`` per sample (amplitude) or per
    window start (rms); the next window's ``next_start`` / ``next_end`` are data times (s),
    valid when ``has_next`` is 1.
    """

    _fields_ = [
        ("window_s", ctypes.c_double),
        ("probability_required", ctypes.c_double),
        ("quiet_now", ctypes.c_double),
        ("next_start", ctypes.c_double),
        ("next_end", ctypes.c_double),
        ("next_probability", ctypes.c_double),
        ("offset", ctypes.c_double * 3),
        ("limit_value", ctypes.c_double * MAX_LIMITS),
        ("name", ctypes.c_uint8 * NAME_BYTES),
        ("point", ctypes.c_uint8 * NAME_BYTES),
        ("go_now", ctypes.c_uint32),
        ("has_next", ctypes.c_uint32),
        ("window", ctypes.c_uint32),
        ("starts", ctypes.c_uint32),
        ("limits", ctypes.c_uint32),
        ("reserved", ctypes.c_uint32),
        ("limit_quantity", ctypes.c_uint32 * MAX_LIMITS),
        ("limit_measure", ctypes.c_uint32 * MAX_LIMITS),
        ("quiet", ctypes.c_double * MAX_SAMPLES),
        ("exceed", (ctypes.c_float * MAX_SAMPLES) * MAX_LIMITS),
        ("motion_mean", (ctypes.c_float * MAX_SAMPLES) * POINT_QUANTITIES),
        ("motion_std", (ctypes.c_float * MAX_SAMPLES) * POINT_QUANTITIES),
    ]

    @staticmethod
    def type_name() -> str:
        """Not a service of its own: the layout's name for ``--layout``."""
        return "shipcast::OperationSlot"


class Operability(ctypes.Structure):
    """``shipcast::Operability.v1``: one forecast's operability answers, 100 288 bytes,
    alignment 8 (``seq``, ``t``, ``dt`` and ``quality`` are the forecast's)."""

    _fields_ = [
        ("version", ctypes.c_uint32),
        ("quality", ctypes.c_uint32),
        ("seq", ctypes.c_uint64),
        ("t", ctypes.c_double),
        ("dt", ctypes.c_double),
        ("samples", ctypes.c_uint32),
        ("members", ctypes.c_uint32),
        ("operations", ctypes.c_uint32),
        ("reserved", ctypes.c_uint32),
        ("model_id", ctypes.c_uint8 * 16),
        ("slots", OperationSlot * MAX_OPERATIONS),
    ]

    @staticmethod
    def type_name() -> str:
        """The iceoryx2 type name the Rust side registers (``#[type_name(...)]``)."""
        return "shipcast::Operability.v1"


class ScanRay(ctypes.Structure):
    """``shipcast::ScanRay.v1``: one ray of a radar scan, 40 bytes: its data time (s), bearing
    (rad, clockwise from the bow), earth azimuth (rad, counter-clockwise from earth x) and the
    antenna's earth position (m)."""

    _fields_ = [
        ("t", ctypes.c_double),
        ("bearing", ctypes.c_double),
        ("azimuth", ctypes.c_double),
        ("x", ctypes.c_double),
        ("y", ctypes.c_double),
    ]

    @staticmethod
    def type_name() -> str:
        return "shipcast::ScanRay.v1"


class WaveScan(ctypes.Structure):
    """``shipcast::WaveScan.v1``: a sector of one wave-radar rotation, 70 728 bytes, alignment 8
    (an input of the daemon, ``crates/msg/src/wave_scan.rs``).

    Ray ``i``'s cell ``j`` is ``values[i * cell_count + j]`` at range
    ``range_min_m + (j + 0.5) * range_cell_m`` along the ray's azimuth; NaN where shadowed.
    A rotation spans samples of the same ``rotation``; ``first_ray`` is where this one starts.
    """

    _fields_ = [
        ("version", ctypes.c_uint32),
        ("kind", ctypes.c_uint32),
        ("seq", ctypes.c_uint64),
        ("t", ctypes.c_double),
        ("rotation", ctypes.c_uint64),
        ("height_m", ctypes.c_double),
        ("range_min_m", ctypes.c_double),
        ("range_cell_m", ctypes.c_double),
        ("first_ray", ctypes.c_uint32),
        ("rotation_rays", ctypes.c_uint32),
        ("ray_count", ctypes.c_uint32),
        ("cell_count", ctypes.c_uint32),
        ("rays", ScanRay * MAX_SCAN_RAYS),
        ("values", ctypes.c_float * MAX_SCAN_VALUES),
    ]

    @staticmethod
    def type_name() -> str:
        return "shipcast::WaveScan.v1"


# The documented sizes (docs/payloads.md). A mismatch would make iceoryx2 refuse the service;
# failing here says why.
assert ctypes.sizeof(Forecast) == 24_744 and ctypes.alignment(Forecast) == 8
assert ctypes.sizeof(Status) == 37_776 and ctypes.alignment(Status) == 8
assert Forecast.mean.offset == 168 and Forecast.std.offset == 12_456
assert Status.record_files.offset == 296 and Status.record_errors.offset == 440
assert Status.wave_scan_rejected.offset == 456 and Status.ticks_caught_up.offset == 544
assert Status.verify_count.offset == 744 and Status.sigma_scale.offset == 31_584
assert ctypes.sizeof(OperationSlot) == 16_704 and ctypes.sizeof(Operability) == 100_288
assert ctypes.alignment(Operability) == 8 and Operability.slots.offset == 64
assert ctypes.sizeof(ScanRay) == 40 and ctypes.sizeof(WaveScan) == 70_728
assert ctypes.alignment(WaveScan) == 8 and WaveScan.rays.offset == 72


def layout() -> dict:
    """Size, alignment and field offsets of every payload here (``--layout``; the Rust test
    ``tests/python_client.rs`` compares them with ``offset_of!``)."""
    out = {}
    for t in (Forecast, Status, Operability, OperationSlot, WaveScan, ScanRay):
        out[t.type_name()] = {
            "size": ctypes.sizeof(t),
            "align": ctypes.alignment(t),
            "fields": {name: getattr(t, name).offset for name, _ in t._fields_},
        }
    return out


# ---------------------------------------------------------------------------------------------
# Conversions to plain Python
# ---------------------------------------------------------------------------------------------


def forecast_to_dict(f: Forecast) -> dict:
    """The forecast as the recordings' ``/forecast`` JSON (``crates/msg/schemas/forecast.schema.json``):
    quality flags by name, model id in hex, per DoF the nowcast and the mean / std trimmed
    to ``horizon`` steps."""
    h = min(int(f.horizon), MAX_HORIZON)
    names, units = dof_names(f.outputs), dof_units(f.outputs)
    return {
        "version": f.version,
        "seq": f.seq,
        "t": f.t,
        "dt": f.dt,
        "horizon": h,
        "members": f.members,
        "outputs": "turning" if f.outputs == OUTPUTS_TURNING else "course_keeping",
        "model_id": bytes(f.model_id).hex(),
        "quality": quality_names(f.quality),
        "warmup_remaining": f.warmup_remaining,
        "valid_steps": f.valid_steps,
        "dofs": [
            {
                "name": names[d],
                "unit": units[d],
                "nowcast_mean": f.nowcast_mean[d],
                "nowcast_std": f.nowcast_std[d],
                "mean": list(f.mean[d][:h]),
                "std": list(f.std[d][:h]),
            }
            for d in range(FORECAST_DOFS)
        ],
    }


def wave_scan_to_dict(w: WaveScan) -> dict:
    """The scan as the recordings' ``/wave_scan`` JSON (``crates/msg/schemas/wave_scan.schema.json``):
    per ray its values (0 where shadowed) and the shadowed cells' indices."""
    rays = min(int(w.ray_count), MAX_SCAN_RAYS)
    cells = min(int(w.cell_count), MAX_SCAN_VALUES // max(rays, 1))
    out_rays = []
    for i in range(rays):
        r = w.rays[i]
        values, shadowed = [], []
        for j in range(cells):
            v = w.values[i * cells + j]
            if v != v:  # NaN: shadowed
                values.append(0.0)
                shadowed.append(j)
            else:
                values.append(v)
        out_rays.append(
            {
                "t": r.t,
                "bearing": r.bearing,
                "azimuth": r.azimuth,
                "x": r.x,
                "y": r.y,
                "values": values,
                "shadowed": shadowed,
            }
        )
    return {
        "version": w.version,
        "seq": w.seq,
        "t": w.t,
        "kind": SCAN_KINDS[w.kind] if w.kind < len(SCAN_KINDS) else f"unknown({w.kind})",
        "rotation": w.rotation,
        "first_ray": w.first_ray,
        "rotation_rays": w.rotation_rays,
        "height_m": w.height_m,
        "range_min_m": w.range_min_m,
        "range_cell_m": w.range_cell_m,
        "cells": cells,
        "rays": out_rays,
    }


def _name(b) -> str:
    raw = bytes(b)
    return raw.split(b"\0", 1)[0].decode("utf-8", errors="replace")


def _slot_to_dict(s: OperationSlot, samples: int) -> dict:
    starts = min(int(s.starts), samples)
    limits = []
    for i in range(min(int(s.limits), MAX_LIMITS)):
        q = int(s.limit_quantity[i])
        quantity, unit = QUANTITIES[q] if q < len(QUANTITIES) else ("unknown", "")
        rms = int(s.limit_measure[i]) == 1
        limits.append(
            {
                "quantity": quantity,
                "measure": MEASURES[rms],
                "value": s.limit_value[i],
                "unit": unit,
                "exceed": list(s.exceed[i][: starts if rms else samples]),
            }
        )
    out = {
        "name": _name(s.name),
        "point": _name(s.point),
        "offset": list(s.offset),
        "window_s": s.window_s,
        "window": s.window,
        "probability_required": s.probability_required,
        "go_now": s.go_now != 0,
        "quiet_now": s.quiet_now,
    }
    if s.has_next:
        out["next_window"] = {
            "start": s.next_start,
            "end": s.next_end,
            "probability": s.next_probability,
        }
    out["quiet"] = list(s.quiet[:starts])
    out["limits"] = limits
    out["motion"] = [
        {
            "quantity": QUANTITIES[k][0],
            "unit": QUANTITIES[k][1],
            "mean": list(s.motion_mean[k][:samples]),
            "std": list(s.motion_std[k][:samples]),
        }
        for k in range(POINT_QUANTITIES)
    ]
    return out


def operability_to_dict(o: Operability) -> dict:
    """The answers as the recordings' ``/operability`` JSON
    (``crates/msg/schemas/operability.schema.json``): names decoded, series trimmed to their counts,
    ``next_window`` absent when there is none."""
    samples = min(int(o.samples), MAX_SAMPLES)
    return {
        "version": o.version,
        "seq": o.seq,
        "t": o.t,
        "dt": o.dt,
        "samples": samples,
        "members": o.members,
        "model_id": bytes(o.model_id).hex(),
        "quality": quality_names(o.quality),
        "operations": [
            _slot_to_dict(o.slots[i], samples)
            for i in range(min(int(o.operations), MAX_OPERATIONS))
        ],
    }


def _age(v: float) -> Optional[float]:
    return None if v != v else v  # NaN (no input yet) -> None


def status_to_dict(s: Status) -> dict:
    """The status as the recordings' ``/status`` JSON (``crates/msg/schemas/status.schema.json``)."""
    return {
        "version": s.version,
        "seq": s.seq,
        "t": s.t,
        "quality": quality_names(s.quality),
        "ticks": s.ticks,
        "forecasts": s.forecasts,
        "late_ticks": s.late_ticks,
        "resyncs": s.resyncs,
        "dead_nodes": s.dead_nodes,
        "ship_state_age": _age(s.ship_state_age),
        "wave_field_age": _age(s.wave_field_age),
        "ship_state_accepted": s.ship_state_accepted,
        "wave_field_accepted": s.wave_field_accepted,
        "ship_state_rejected": dict(zip(REJECT_REASONS, s.ship_state_rejected)),
        "wave_field_rejected": dict(zip(REJECT_REASONS, s.wave_field_rejected)),
        "tick_compute": s.tick_compute,
        "tick_compute_p99": s.tick_compute_p99,
        "recorder": RECORDER_STATES[s.recorder] if s.recorder < 3 else "failed",
        "members": s.members,
        "recorded": s.recorded,
        "record_dropped": s.record_dropped,
        "record_files": s.record_files,
        "wave_record_accepted": s.wave_record_accepted,
        "wave_record_rejected": dict(zip(REJECT_REASONS, s.wave_record_rejected)),
        "reconstructions": s.reconstructions,
        "reconstruction_failures": s.reconstruction_failures,
        "reconstruction_compute": s.reconstruction_compute,
        "tick_failures": s.tick_failures,
        "forecasts_withheld": s.forecasts_withheld,
        "ship_state_pose_invalid": s.ship_state_pose_invalid,
        "record_errors": s.record_errors,
        "wave_scan_accepted": s.wave_scan_accepted,
        "wave_scan_rejected": dict(zip(REJECT_REASONS, s.wave_scan_rejected)),
        "operability_withheld": s.operability_withheld,
        "ticks_caught_up": s.ticks_caught_up,
        "rollout_members": s.rollout_members,
        "rollout_horizon": s.rollout_horizon,
        "ticks_shed": s.ticks_shed,
        "demand": s.demand,
        **_verification_dicts(s),
    }


def _verification_dicts(s: Status) -> dict:
    """The status's ``verification`` and ``envelope`` as in the recordings (absent when the
    live verification is off; an unknown value is left out, as the recordings do)."""
    n = min(s.verify_leads, VERIFY_LEADS)
    if n == 0:
        return {}
    names = dof_names(s.outputs)
    scores = ("verify_skill", "verify_rmse", "verify_within_1sigma", "verify_within_2sigma")
    # The leads every score is known for: a prefix (leads come true in order).
    m = 0
    while m < n and all(getattr(s, k)[d][m] == getattr(s, k)[d][m] for k in scores for d in range(6)):
        m += 1

    def dof(d: int) -> dict:
        out = {"name": names[d]}
        if s.nowcast_skill[d] == s.nowcast_skill[d]:  # not NaN
            out["nowcast_skill"] = s.nowcast_skill[d]
        out["count"] = list(s.verify_count[d][:n])
        for key, field in zip(("skill", "rmse", "within_1sigma", "within_2sigma"), scores):
            out[key] = list(getattr(s, field)[d][:m])
        out["sigma_scale"] = list(s.sigma_scale[d][:n])
        return out

    def quantity(i: int, name: str, unit: str) -> dict:
        out = {"name": name, "unit": unit}
        for key, v in (("value", s.envelope_value[i]), ("outside_by", s.envelope_outside_by[i])):
            if v == v:
                out[key] = v
        return out

    return {
        "verification": {
            "window_s": s.verify_window_s,
            "scored": s.verify_scored,
            "leads": n,
            "scored_leads": m,
            "dofs": [dof(d) for d in range(6)],
        },
        "envelope": {
            "known": s.envelope_known != 0,
            "outside": [q for i, (q, _) in enumerate(ENVELOPE_QUANTITIES) if s.envelope_outside & (1 << i)],
            "quantities": [quantity(i, q, u) for i, (q, u) in enumerate(ENVELOPE_QUANTITIES)],
        },
    }


# ---------------------------------------------------------------------------------------------
# iceoryx2
# ---------------------------------------------------------------------------------------------

# Service settings: identical to crates/daemon/src/ipc.rs (iceoryx2 refuses to open a service whose
# settings differ from its creator's).
HISTORY = 1  # a late joiner gets the latest forecast / status
SUBSCRIBER_BUFFER = 16  # samples buffered per subscriber; a slower client loses the oldest
MAX_PUBLISHERS = 4
MAX_SUBSCRIBERS = 16
MAX_NODES = 32


@dataclass
class _Stream:
    """One output stream of the daemon: its subscriber and the listener woken per sample."""

    name: str
    payload: type
    subscriber: object
    listener: object


@dataclass
class ClientStats:
    """What a client saw: forecasts, operability answers, statuses and gaps in the forecast
    sequence."""

    forecasts: int = 0
    operabilities: int = 0
    statuses: int = 0
    #: ``/wave_scan`` samples (with ``scans=True``).
    scans: int = 0
    #: Forecasts missed between two received ones (seq gaps): the client was too slow for
    #: its 16-sample buffer, or started late.
    missed: int = 0
    last_seq: Optional[int] = field(default=None)


class ShipcastClient:
    """Subscribes to ``<prefix>forecast``, ``<prefix>operability`` and ``<prefix>status`` of a
    running ``shipcast serve``.

    The services are opened or created, so the client may start before the daemon. Samples
    are copied out of shared memory before they are handed over (the daemon's publisher gets
    its slot back at once). Use :meth:`receive` to wait for the next samples::

        client = ShipcastClient("shipcast/")
        for msg in client.receive(timeout=5.0):
            if isinstance(msg, Forecast):
                ...
            elif isinstance(msg, Operability):
                go = [(s.go_now, s.next_start) for s in msg.slots[: msg.operations]]
    """

    def __init__(
        self,
        prefix: str = "shipcast/",
        node_name: str = "shipcast-py-client",
        scans: bool = False,
    ):
        """``scans``: also subscribe to the daemon's ``<prefix>wave_scan`` input (a wave
        radar's scan sectors, :class:`WaveScan`)."""
        iox2.set_log_level_from_env_or(iox2.LogLevel.Error)
        self.prefix = prefix
        self.node = (
            iox2.NodeBuilder.new()
            .name(iox2.NodeName.new(node_name))
            .create(iox2.ServiceType.Ipc)
        )
        self.stats = ClientStats()
        self.latest_status: Optional[Status] = None
        self._streams = [
            self._open(prefix + "forecast", Forecast),
            self._open(prefix + "operability", Operability),
            self._open(prefix + "status", Status),
        ]
        if scans:
            # An input of the daemon: no overflow (docs/payloads.md).
            self._streams.append(self._open(prefix + "wave_scan", WaveScan, overflow=False))
        self._waitset = iox2.WaitSetBuilder.new().create(iox2.ServiceType.Ipc)
        # The guards must live as long as the attachments.
        self._guards = [
            self._waitset.attach_notification(s.listener) for s in self._streams
        ]

    def _open(self, name: str, payload: type, overflow: bool = True) -> _Stream:
        """Opens a daemon stream (an output unless ``overflow`` is False): publish-subscribe
        plus its event service."""
        service_name = iox2.ServiceName.new(name)
        pubsub = (
            self.node.service_builder(service_name)
            .publish_subscribe(payload)
            .history_size(HISTORY)
            .subscriber_max_buffer_size(SUBSCRIBER_BUFFER)
            .max_publishers(MAX_PUBLISHERS)
            .max_subscribers(MAX_SUBSCRIBERS)
            .max_nodes(MAX_NODES)
            .enable_safe_overflow(overflow)  # outputs overwrite the oldest sample
            .open_or_create()
        )
        event = (
            self.node.service_builder(service_name)
            .event()
            .max_notifiers(MAX_PUBLISHERS)
            .max_listeners(MAX_SUBSCRIBERS)
            .max_nodes(MAX_NODES)
            .open_or_create()
        )
        return _Stream(
            name=name,
            payload=payload,
            subscriber=pubsub.subscriber_builder().create(),
            listener=event.listener_builder().create(),
        )

    def _drain(self, stream: _Stream) -> Iterator[Union[Forecast, Operability, Status]]:
        stream.listener.try_wait()  # consume the wake-ups, or the WaitSet fires again at once
        while True:
            sample = stream.subscriber.receive()
            if sample is None:
                return
            copy = stream.payload()
            ctypes.memmove(ctypes.byref(copy), sample.payload_ptr, ctypes.sizeof(copy))
            sample.delete()  # hand the slot back now
            yield copy

    def receive(self, timeout: float) -> Iterator[Union[Forecast, Operability, Status]]:
        """Waits up to ``timeout`` seconds for samples, then yields every one waiting,
        forecasts, operability answers and statuses (each a copy). Yields nothing on a timeout. Raises
        ``KeyboardInterrupt`` on SIGINT / SIGTERM (iceoryx2 catches them in the wait)."""
        _, result = self._waitset.wait_and_process_with_timeout(
            iox2.Duration.from_secs_f64(max(timeout, 0.0))
        )
        if result in (
            iox2.WaitSetRunResult.TerminationRequest,
            iox2.WaitSetRunResult.Interrupt,
        ):
            raise KeyboardInterrupt
        for stream in self._streams:
            for msg in self._drain(stream):
                if isinstance(msg, Forecast):
                    self._note_forecast(msg)
                elif isinstance(msg, Operability):
                    self.stats.operabilities += 1
                elif isinstance(msg, WaveScan):
                    self.stats.scans += 1
                else:
                    self.stats.statuses += 1
                    self.latest_status = msg
                yield msg

    def _note_forecast(self, f: Forecast) -> None:
        s = self.stats
        s.forecasts += 1
        if s.last_seq is not None and f.seq > s.last_seq + 1:
            s.missed += f.seq - s.last_seq - 1
        s.last_seq = f.seq


# ---------------------------------------------------------------------------------------------
# The command line
# ---------------------------------------------------------------------------------------------


def forecast_line(f: Forecast) -> str:
    """One human-readable line: nowcast of heave, roll, pitch and mean ± 2σ at the horizon's
    end, then the flags."""
    h = min(int(f.horizon), MAX_HORIZON)
    deg = 57.29577951308232
    parts = [f"t={f.t:8.1f} s  seq={f.seq:<6d}"]
    dofs = ((2, "heave", 1.0, "m"), (3, "roll", deg, "°"), (4, "pitch", deg, "°"))
    for d, label, scale, unit in dofs:
        now = f.nowcast_mean[d] * scale
        if h > 0:
            end_m, end_s = f.mean[d][h - 1] * scale, 2.0 * f.std[d][h - 1] * scale
            parts.append(f"{label} {now:+6.2f}{unit} → {end_m:+6.2f}±{end_s:.2f}")
        else:
            parts.append(f"{label} {now:+6.2f}{unit}")
    flags = quality_names(f.quality)
    parts.append("ok" if not flags else ",".join(flags))
    return "  ".join(parts)


def operability_line(o: Operability) -> str:
    """One human-readable line: per operation GO or NO-GO now and the next quiet window."""
    parts = [f"t={o.t:8.1f} s  seq={o.seq:<6d}"]
    for s in o.slots[: min(int(o.operations), MAX_OPERATIONS)]:
        state = "GO" if s.go_now else "NO-GO"
        if s.has_next:
            nxt = f"next +{s.next_start - o.t:.1f}..+{s.next_end - o.t:.1f} s p={s.next_probability:.2f}"
        else:
            nxt = "no window"
        parts.append(f"{_name(s.name)} {state} (p={s.quiet_now:.2f}, {nxt})")
    return "  ".join(parts)


def scan_line(w: WaveScan) -> str:
    """One human-readable line: the rotation, its rays here and the shadowed share."""
    n = min(int(w.ray_count) * int(w.cell_count), MAX_SCAN_VALUES)
    hidden = sum(1 for v in w.values[:n] if v != v)
    kind = SCAN_KINDS[w.kind] if w.kind < len(SCAN_KINDS) else "?"
    return (
        f"t={w.t:8.2f} s  seq={w.seq:<6d} rotation {w.rotation} rays "
        f"{w.first_ray}..{w.first_ray + w.ray_count} of {w.rotation_rays} "
        f"({w.cell_count} cells, {kind}), shadowed {hidden / max(n, 1):.0%}"
    )


def main(argv: Optional[list[str]] = None) -> int:
    """Runs the command line (see the module docstring)."""
    p = argparse.ArgumentParser(
        description="Receive shipcast forecasts over iceoryx2 (the daemon: shipcast serve)."
    )
    p.add_argument(
        "--prefix", default="shipcast/", help="service name prefix (default shipcast/)"
    )
    p.add_argument(
        "--count", type=int, default=0, help="exit after N forecasts (0 = until Ctrl-C)"
    )
    p.add_argument(
        "--timeout",
        type=float,
        default=0.0,
        help="give up after S seconds without the forecasts asked for (0 = never); exit 1",
    )
    p.add_argument(
        "--json", action="store_true", help="one JSON line per forecast on stdout"
    )
    p.add_argument(
        "--operability",
        action="store_true",
        help="print the operability answers instead of the forecasts (--count counts them)",
    )
    p.add_argument(
        "--scans",
        action="store_true",
        help="print the /wave_scan sectors a radar publishes instead (--count counts them)",
    )
    p.add_argument(
        "--layout", action="store_true", help="print the payload layouts as JSON and exit"
    )
    p.add_argument("--node-name", default="shipcast-py-client", help="iceoryx2 node name")
    a = p.parse_args(argv)
    if a.layout:
        print(json.dumps(layout(), indent=1))
        return 0
    if a.count < 0 or a.timeout < 0:
        p.error("--count and --timeout must be >= 0")

    try:
        client = ShipcastClient(a.prefix, a.node_name, scans=a.scans)
    except Exception as e:  # iceoryx2 raises its own exception types
        print(f"shipcast_client: opening {a.prefix}forecast: {e!r}", file=sys.stderr)
        return 2
    # Diagnostics go to stderr; stdout carries only forecasts. The line tells scripts (and the
    # tests) that the subscription exists.
    print(
        f"shipcast_client: subscribed to {a.prefix}forecast, {a.prefix}operability and "
        f"{a.prefix}status",
        file=sys.stderr,
        flush=True,
    )
    started = time.monotonic()
    kind = WaveScan if a.scans else Operability if a.operability else Forecast

    def seen() -> int:
        s = client.stats
        return s.scans if a.scans else s.operabilities if a.operability else s.forecasts

    try:
        while a.count == 0 or seen() < a.count:
            wait = 1.0
            if a.timeout > 0:
                wait = a.timeout - (time.monotonic() - started)
                if wait <= 0:
                    print(
                        f"shipcast_client: timeout: {seen()} of {a.count} "
                        f"{'operability answers' if a.operability else 'forecasts'} in {a.timeout} s",
                        file=sys.stderr,
                    )
                    return 1
            for msg in client.receive(min(wait, 1.0)):
                if not isinstance(msg, kind):
                    continue
                if a.json:
                    to_dict = (
                        wave_scan_to_dict
                        if a.scans
                        else operability_to_dict if a.operability else forecast_to_dict
                    )
                    print(json.dumps(to_dict(msg), separators=(",", ":")), flush=True)
                elif a.scans:
                    print(scan_line(msg), flush=True)
                elif a.operability:
                    print(operability_line(msg), flush=True)
                else:
                    print(forecast_line(msg), flush=True)
                if a.count and seen() >= a.count:
                    break
    except KeyboardInterrupt:
        pass
    except BrokenPipeError:
        return 0
    s = client.stats
    status = client.latest_status
    recorder = "?"
    if status is not None:
        recorder = status_to_dict(status)["recorder"]
    print(
        f"shipcast_client: {s.forecasts} forecasts, {s.operabilities} operability answers, "
        f"{s.statuses} statuses, {s.scans} scans, {s.missed} missed; "
        f"recorder {recorder}",
        file=sys.stderr,
    )
    return 0


if __name__ == "__main__":
    sys.exit(main())
