"""``sloshlab identify``: fit declared model parameters on a training set, test on the rest."""

from __future__ import annotations

import argparse
import sys
from pathlib import Path
from typing import Any

from sloshlab.cli._common import add_dataset_container_arguments

__all__ = ["register"]

_DESCRIPTION = """\
Fit the declared parameters of one sloshing model (--fit zeta,alpha) on a declared
training set and report the errors on every other measured series of DATASET, per
family. The training set is either motion families (--train-family Lemniscate) or the
force/torque free decay only (--train ft-decay: omega and zeta from a damped-sine fit of
measured/ft_and_joint_bags/290425_y_noRot_ft.csv, no sloshing-height series used).

No parameter is ever fitted on a test series: the training and test series are
disjoint (checked), and both lists are written to identify.json. The loss is the mean
E%^2 over the training motions (E% = thesis eq. 4.9, xcorr alignment, window 1.5 Te),
minimised by scipy.optimize (Nelder-Mead within bounds).

Outputs in DIR: identify.json (model, fitted values and start values, bounds, which
data trained what, per-family table), families.csv (split,family,model,n,median/mean/
max |E%|, signed mean) and per_motion.csv (split,motion,family,E_pct for the start and
the fitted parameters).

Example:
  sloshlab identify ../shared/data/matrix --model NL2 --fit alpha --train-family Lemniscate -o id/
  sloshlab identify ../shared/data/matrix --model NL2 --fit omega,zeta --train ft-decay -o id/
"""

FT_DECAY = "ft-decay"
_FT_FILE = Path("measured/ft_and_joint_bags/290425_y_noRot_ft.csv")


def register(subparsers: argparse._SubParsersAction) -> None:  # type: ignore[type-arg]
    """Add the ``identify`` subcommand."""
    p = subparsers.add_parser(
        "identify",
        help="fit model parameters on a training set and test them on the other families",
        description=_DESCRIPTION,
        formatter_class=argparse.RawDescriptionHelpFormatter,
    )
    p.add_argument("dataset", type=Path, metavar="DATASET", help="data-set folder")
    p.add_argument(
        "-o",
        "--output",
        required=True,
        type=Path,
        metavar="DIR",
        help="output folder (created)",
    )
    p.add_argument(
        "--model", required=True, metavar="NAME", help="model to fit, e.g. NL2"
    )
    p.add_argument(
        "--fit",
        required=True,
        metavar="P[,P...]",
        help="parameters to fit: omega, zeta, alpha, w, mass_height",
    )
    group = p.add_mutually_exclusive_group(required=True)
    group.add_argument(
        "--train-family",
        nargs="+",
        metavar="FAMILY",
        help="train on these families (Lemniscate, RotDec, TranslRotDec)",
    )
    group.add_argument(
        "--train",
        choices=(FT_DECAY,),
        help="train on the F/T free decay only (omega and zeta)",
    )
    p.add_argument(
        "--ft-file",
        type=Path,
        metavar="CSV",
        help=f"F/T free-decay CSV (default DATASET/{_FT_FILE})",
    )
    p.add_argument("--ft-column", default="Fy_N", help="F/T column (default Fy_N)")
    p.add_argument(
        "--ft-start",
        type=float,
        default=3.0,
        metavar="S",
        help="free-decay window start [s] (default 3.0, after the motion)",
    )
    add_dataset_container_arguments(p, radius=0.049, fill_height=0.08)
    p.add_argument(
        "--height",
        choices=("gamma_l", "gamma_nl", "tan", "rad", "vert"),
        help="height formula of the model (default: the model's own)",
    )
    p.add_argument(
        "--max-evaluations",
        type=int,
        default=120,
        metavar="N",
        help="loss evaluations allowed (default 120)",
    )
    p.set_defaults(func=_run)


def _read_ft(path: Path, column: str) -> tuple[Any, Any]:
    """Time ``t_rel_s`` [s] and ``column`` of an F/T CSV (row-numbered errors)."""
    from sloshlab.tables import read_table

    table = read_table(path, sep=",", header="required")
    values = table.numbers(table.index(["t_rel_s", column]))
    return values[:, 0], values[:, 1]


def _run(args: argparse.Namespace) -> int:
    import csv
    import json

    from sloshlab.analysis.families import family_table
    from sloshlab.campaign.validation import prepare_pairs, score_prepared
    from sloshlab.errors import ConfigError, SloshlabError
    from sloshlab.sloshing import MODEL_NAMES, Container
    from sloshlab.sloshing.identify import (
        FITTABLE,
        check_disjoint,
        container_from_decay,
        fit_container,
        identify_decay,
    )

    if args.model not in MODEL_NAMES:
        msg = f"unknown model {args.model!r}; choose one of: {', '.join(MODEL_NAMES)}"
        raise ConfigError(msg)
    names = [n.strip() for n in args.fit.split(",") if n.strip()]
    from sloshlab.cli._common import check_container

    base = Container(*check_container(args.radius, args.fill_height))
    pairs = prepare_pairs(args.dataset)
    popts = {"height": args.height} if args.height else {}
    families = sorted({p.family for p in pairs})
    trained_on: dict[str, Any]
    if args.train_family:
        unknown = [f for f in args.train_family if f not in families]
        if unknown:
            msg = f"unknown family {unknown}; {args.dataset} has {', '.join(families)}"
            raise ConfigError(msg)
        train = [p for p in pairs if p.family in args.train_family]
        test = [p for p in pairs if p.family not in args.train_family]
        if not test:
            msg = "every family is in the training set: nothing is left to test on"
            raise ConfigError(msg)
        check_disjoint([p.name for p in train], [p.name for p in test])

        def loss(c: Container) -> float:
            errs = [
                score_prepared(
                    p, c, args.model, predict_options=popts
                ).scores.peak_error_pct
                for p in train
            ]
            return float(sum(e * e for e in errs) / len(errs))

        fit = fit_container(base, names, loss, max_evaluations=args.max_evaluations)
        fitted = fit.container
        trained_on = {
            "kind": "families",
            "families": list(args.train_family),
            "series": [p.name for p in train],
            "loss": "mean E_pct^2 over the training series",
            "loss_value": fit.loss,
            "evaluations": fit.n_evaluations,
            "converged": fit.success,
            "message": fit.message,
        }
        values, start = fit.values, fit.start
    else:
        ft = args.ft_file or (args.dataset / _FT_FILE)
        t, y = _read_ft(ft, args.ft_column)
        decay = identify_decay(t, y, t_start=args.ft_start)
        fitted = container_from_decay(base, decay, names)
        test = list(pairs)
        check_disjoint([str(ft)], [p.name for p in test])
        trained_on = {
            "kind": FT_DECAY,
            "series": [f"{ft} column {args.ft_column} from t = {args.ft_start} s"],
            "decay_fit": {
                "omega_rad_s": decay.omega,
                "zeta": decay.zeta,
                "rms_residual": decay.rms_residual,
            },
        }
        values = {n: float(getattr(decay, n)) for n in names}
        start = {n: float(getattr(base.mode(1), n)) for n in names}
    # score the start and the fitted parameters on every series, keeping the split
    rows: list[dict[str, Any]] = []
    train_names = set(trained_on["series"]) if args.train_family else set()
    failures: list[str] = []
    for label, container in (("start", base), ("fitted", fitted)):
        for p in pairs:
            split = "train" if p.name in train_names else "test"
            try:
                e = score_prepared(
                    p, container, args.model, predict_options=popts
                ).scores.peak_error_pct
            except SloshlabError as err:
                failures.append(f"{label} {p.name}: {err}")
                continue
            rows.append(
                {
                    "params": label,
                    "split": split,
                    "motion": p.name,
                    "family": p.family,
                    "model": f"{args.model} ({label})",
                    "E_pct": e,
                }
            )
    table = []
    for label in ("start", "fitted"):
        for split in ("train", "test"):
            sel = [r for r in rows if r["params"] == label and r["split"] == split]
            if sel:
                for r in family_table(sel):
                    table.append({"split": split, "params": label, **r})
    out: Path = args.output
    out.mkdir(parents=True, exist_ok=True)
    report = {
        "model": args.model,
        "predict_options": popts,
        "fitted_parameters": names,
        "values": values,
        "start_values": start,
        "bounds": {n: FITTABLE[n] for n in names},
        "trained_on": trained_on,
        "tested_on": sorted({p.name for p in pairs} - train_names),
        "train_test_disjoint": True,
        "families": table,
        "failures": failures,
    }
    (out / "identify.json").write_text(json.dumps(report, indent=2) + "\n")
    with (out / "families.csv").open("w", newline="") as fh:
        cols = [
            "split",
            "params",
            "family",
            "model",
            "n",
            "median_abs_E_pct",
            "mean_abs_E_pct",
            "max_abs_E_pct",
            "signed_mean_E_pct",
            "motions",
        ]
        w = csv.DictWriter(fh, fieldnames=cols)
        w.writeheader()
        w.writerows(
            {k: (f"{v:.3f}" if isinstance(v, float) else v) for k, v in r.items()}
            for r in table
        )
    with (out / "per_motion.csv").open("w", newline="") as fh:
        w = csv.DictWriter(
            fh,
            fieldnames=["params", "split", "motion", "family", "E_pct"],
            extrasaction="ignore",
        )
        w.writeheader()
        w.writerows({**r, "E_pct": f"{r['E_pct']:.3f}"} for r in rows)
    fitted_txt = ", ".join(
        f"{n} = {values[n]:.6g} (start {start[n]:.6g})" for n in names
    )
    print(f"{args.model}: {fitted_txt}")
    print(f"trained on {trained_on['kind']}: {', '.join(trained_on['series'])}")
    print("tested on: " + ", ".join(report["tested_on"]))
    print("|E%| median / mean / max (signed mean):")
    for r in table:
        print(
            f"  {r['params']:<6s} {r['split']:<5s} {r['family']:<13s} "
            f"{r['median_abs_E_pct']:5.1f} / {r['mean_abs_E_pct']:5.1f} / "
            f"{r['max_abs_E_pct']:5.1f} ({r['signed_mean_E_pct']:+.1f})"
        )
    for f in failures:
        print(f"  failed: {f}", file=sys.stderr)
    print(f"wrote {out / 'identify.json'}")
    return 3 if failures else 0
