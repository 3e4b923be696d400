"""Build the sample report from the checked-in field day (``sample_data/campaign``), end to end.

    python -m reports.sample_report --out sample_data/sample_report.pdf

Ingests every export of the campaign into a store, simulates an independent class-D road
realisation of the paper model at the recording's rate and length (seed 11; the campaign's run 1
used seed 1, so this is a fair comparison, not the same noise), runs the paper's Bayesian
optimisation (pulse excitation, 30 calls, seed 0), and writes the report of run 1 (channel Z at
the front-frame sensor, ``frame:3.5:0``). The intermediate files live in a temporary folder,
named there with short relative names so the report's title page reads cleanly.
"""

from __future__ import annotations

import argparse
import contextlib
import dataclasses
import os
import sys
import tempfile
import warnings
from pathlib import Path

from ingest import Store, read_file
from reports.build import ReportSummary, build_report
from reports.pdf import write_pdf
from toolkit.defaults import ROAD_CLASS, SPEED_M_S
from toolkit.excitation import RoadExcitation
from toolkit.model import PAPER_MODEL_PATH, load_model
from toolkit.optimize import optimize, save_optimization
from toolkit.simulate import save_simulation, simulate

REPO = Path(__file__).resolve().parent.parent
CAMPAIGN = REPO / "sample_data" / "campaign"
RECORDING = "2025-09-14_field3_run01_frontframe"
SENSOR_DOF = "frame:3.5:0"
SIM_SEED = 11
EXPORT_SUFFIXES = (".txt", ".asc", ".mat", ".uff")


def ingest_campaign(store_path, campaign_dir=CAMPAIGN) -> list[str]:
    """Every export of the folder into ``store_path`` (MAT channels named X, Y, Z); source paths relative to the repo."""
    names = []
    store = Store(store_path)
    for path in sorted(Path(campaign_dir).iterdir()):
        if path.suffix.lower() not in EXPORT_SUFFIXES:
            continue
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")  # kept in Recording.warnings and printed by the report
            rec = read_file(path, channels="X,Y,Z" if path.suffix.lower() == ".mat" else None)
        with contextlib.suppress(ValueError):
            rec = dataclasses.replace(rec, source_path=os.path.relpath(path, REPO))
        names.append(store.write_recording(rec, path.stem).name)
    return names


def build_sample_report(out_path, *, campaign_dir=CAMPAIGN, n_calls: int = 30) -> ReportSummary:
    """The sample report of run 1 with a simulation and a BO run, written to ``out_path``."""
    out_path = Path(out_path).resolve()
    model = load_model(PAPER_MODEL_PATH)
    with tempfile.TemporaryDirectory(prefix="harvib-sample-") as tmp, contextlib.chdir(tmp):
        ingest_campaign("field-day-2025-09-14.h5", campaign_dir)
        rec = Store("field-day-2025-09-14.h5", create=False).read_recording(RECORDING)
        sim = simulate(model, RoadExcitation(road_class=ROAD_CLASS, speed_m_s=SPEED_M_S), duration_s=rec.duration_s, fs=rec.fs,
                       seed=SIM_SEED)  # fmt: skip
        save_simulation(sim, "simulation.h5", f"road_D_seed{SIM_SEED}")
        save_optimization(optimize(model, n_calls=n_calls, seed=0), "optimisation.h5", "bo_pulse_seed0")
        summary = build_report("field-day-2025-09-14.h5", RECORDING, sim_path="simulation.h5", dof=SENSOR_DOF,
                               bo_path="optimisation.h5", model_path=PAPER_MODEL_PATH,
                               out_path="report.pdf")  # fmt: skip
        out_path.parent.mkdir(parents=True, exist_ok=True)
        write_pdf(out_path, Path("report.pdf").read_bytes())  # never a half-copied sample report
    return dataclasses.replace(summary, path=str(out_path))


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--out", default=str(REPO / "sample_data" / "sample_report.pdf"))
    parser.add_argument("--n-calls", type=int, default=30)
    args = parser.parse_args(argv)
    s = build_sample_report(args.out, n_calls=args.n_calls)
    print(f"wrote {s.path}: {s.pages} pages, verdict {s.verdict} (RMS error {s.rms_error_percent:.3g} %)")
    return 0


if __name__ == "__main__":
    sys.exit(main())
