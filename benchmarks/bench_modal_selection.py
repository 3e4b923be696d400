"""How often the pLSCF mode selection finds the paper model's modes 7-9 in short simulated records.

The report's setting: 30 s at 1 kHz of the paper model (class D, 0.58 m/s, internal sources on), H1 of
the vertical acceleration at three frame points per road elevation, 13 averages (0.217 Hz bins),
0.5-12 Hz. Per run the identified modes within 3 % of model modes 7, 8, 9 are counted, and every mode
more than 3 % from all model modes is listed. ``--old`` uses order-to-order stability alone (a pole
stable in 60 % of the upper orders; the selection before issue 25's audit).

    python benchmarks/bench_modal_selection.py [--runs 18] [--old]
"""

from __future__ import annotations

import argparse
import os
import sys

import numpy as np

sys.path.insert(0, os.path.dirname(os.path.dirname(os.path.abspath(__file__))))

POINTS = (("frame", 3.5, 0.0), ("frame", 0.6, -1.0), ("frame", 0.6, 1.0))


def _old_select(diagram, max_order):
    """Clusters of order-to-order stable poles present in MIN_STABLE_SHARE of the upper orders."""
    from toolkit import modal_id as mi

    upper = diagram[
        (diagram["order"] > max_order // 2) & diagram["stable"] & (diagram["damping_ratio"] < mi.MAX_ZETA)
    ]
    out = []
    for fi in upper.sort_values("frequency_hz")["frequency_hz"]:
        if any(abs(fi - g[0]) <= 2 * mi.STABLE_DF * g[0] for g in out):
            continue
        near = upper[np.abs(upper["frequency_hz"] - fi) <= 2 * mi.STABLE_DF * fi]
        if near["order"].nunique() >= mi.MIN_STABLE_SHARE * (max_order - max_order // 2):
            out.append(
                (
                    float(near["frequency_hz"].median()),
                    float(near["damping_ratio"].median()),
                    int(near["order"].nunique()),
                )
            )
    return out


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--runs", type=int, default=18)
    ap.add_argument("--old", action="store_true")
    args = ap.parse_args(argv)
    from toolkit import modal_id, transfer
    from toolkit.excitation import RoadExcitation
    from toolkit.model import PAPER_MODEL_PATH, load_model
    from toolkit.modes import modal_analysis
    from toolkit.road import road_coefficient
    from toolkit.simulate import simulate

    if args.old:
        modal_id._select = _old_select
    model = load_model(PAPER_MODEL_PATH)
    fn_model = modal_analysis(model).modes["frequency_hz"].to_numpy()
    road = RoadExcitation(speed_m_s=0.58, gq_n0_m3=road_coefficient("D"))
    found, other = {7: 0, 8: 0, 9: 0}, []
    for seed in range(100, 100 + args.runs):
        sim = simulate(model, road, duration_s=30.0, fs=1000.0, seed=seed)
        q = sim.road.iloc[:, 0].to_numpy()
        resp = [
            transfer.frf(q, sim.point_acceleration(*p), 1000.0, resolution_hz=13 / 2 / 30) for p in POINTS
        ]
        for m in transfer.identify(resp, fmin_hz=0.5, fmax_hz=12.0).modes:
            j = int(np.argmin(np.abs(fn_model - m.frequency_hz)))
            err = m.frequency_hz / fn_model[j] - 1
            if abs(err) < 0.03 and j + 1 in found:
                found[j + 1] += 1
            elif abs(err) >= 0.03:
                other.append(f"seed {seed}: {m.frequency_hz:.3f} Hz zeta {m.damping_ratio:.3f}")
    print(
        f"{'order-to-order' if args.old else 'cluster'} selection, {args.runs} runs of 30 s: modes 7, 8, 9 found "
        f"in {found[7]}, {found[8]}, {found[9]}; {len(other)} modes > 3 % from every model mode {other}"
    )
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
