"""Command line: ``python -m wheelgp <command>``.

``predict SURROGATE INPUT... -o OUT``: predict the target of new runs (files or
folders of CSV/Parquet run files in the ingest contract) with a surrogate folder
(``results/<dataset>/surrogate``); writes ``run_id, step, mean, std, in_domain``
as Parquet (or CSV when OUT ends in ``.csv``) and prints one line saying how
many rows lie outside the training domain. Bad input: one line naming the file,
row and column, exit status 2, nothing written.
"""

from __future__ import annotations

import argparse
import sys

from wheelgp.errors import WheelgpError


def _predict(args) -> int:
    from wheelgp.io import atomic_path, write_parquet
    from wheelgp.surrogate import Surrogate
    from wheelgp.surrogate.files import read_new_runs

    surrogate = Surrogate.load(args.surrogate)
    runs, maps = read_new_runs(args.inputs, surrogate)
    out = surrogate.predict(runs, height_maps=maps)
    if str(args.output).lower().endswith(".csv"):
        with atomic_path(args.output) as tmp:
            out.to_csv(tmp, index=False)
    else:
        write_parquet(out, args.output)
    outside = int((~out["in_domain"]).sum())
    print(
        f"predict: {len(out)} rows of {out['run_id'].nunique()} run(s) -> {args.output};"
        f" {outside} row(s) ({100 * outside / max(len(out), 1):.1f} %) outside the training"
        " domain"
    )
    return 0


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(prog="python -m wheelgp", description=__doc__.split("\n")[0])
    commands = parser.add_subparsers(dest="command", required=True)
    predict = commands.add_parser("predict", help="predict new runs with a surrogate folder")
    predict.add_argument("surrogate", help="surrogate folder, e.g. results/scm/surrogate")
    predict.add_argument("inputs", nargs="+", help="run files (CSV/Parquet) or folders of them")
    predict.add_argument("-o", "--output", required=True, help="predictions (.parquet or .csv)")
    args = parser.parse_args(argv)
    try:
        return _predict(args)
    except WheelgpError as error:
        print(str(error).splitlines()[0], file=sys.stderr)
        return 2


if __name__ == "__main__":
    sys.exit(main())
