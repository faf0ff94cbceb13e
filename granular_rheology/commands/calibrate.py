"""``granular-rheology calibrate``: fit the law to a CSV file of measurements."""

from __future__ import annotations

import argparse
import json

from constitutive.calibration import FORMS, calibrate_csv
from constitutive.params import resolve


def _bound(text: str) -> tuple[str, tuple[float, float]]:
    try:
        name, rng = text.split("=", 1)
        lo, hi = rng.split(":", 1)
        return name.strip(), (float(lo), float(hi))
    except ValueError:
        raise argparse.ArgumentTypeError(f"bound must read NAME=LOW:HIGH, got {text!r}") from None


def register(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser(
        "calibrate",
        help="fit mu(I), mu(I, Wi), mu(J) or mu(J, Wi) to a CSV file",
        description=(
            "Fit the law to columns of a CSV file: I or J, mu, and optionally Wi (or shear_rate "
            "and Gamma). Writes DIR/calibrated_parameters.json and DIR/calibration_residuals.png."
        ),
    )
    p.add_argument("data", help="CSV file with a header row")
    p.add_argument("--form", choices=sorted(FORMS), default=None, help="law to fit (default: from columns)")
    p.add_argument("--out", default="calibration", help="output directory (default: ./calibration)")
    p.add_argument("--bound", type=_bound, action="append", default=[], help="NAME=LOW:HIGH, repeatable")
    p.add_argument("--base", default="glass-beads", help="preset or file for the fields not fitted")
    p.add_argument("--no-plot", action="store_true", help="do not write the residual plot")
    p.add_argument("--json", action="store_true", help="print the fit summary as JSON")
    p.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    result, _params, written = calibrate_csv(
        args.data,
        form=args.form,
        out_dir=args.out,
        bounds=dict(args.bound),
        base=resolve(args.base),
        plot=not args.no_plot,
    )
    summary = result.summary() | {"written": [str(w) for w in written]}
    if args.json:
        print(json.dumps(summary, indent=2))
        return 0
    print(f"fit {result.form} to {result.n_points} points: relative RMS residual {result.residual_rms:.3g}")
    for k, v in result.values.items():
        print(f"  {k:>4} = {v:.6g} +- {result.stderr[k]:.2g}")
    for w in written:
        print(f"wrote {w}")
    return 0
