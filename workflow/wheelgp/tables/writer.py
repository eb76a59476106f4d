"""Every table a person reads is written three ways: Parquet, CSV and Markdown."""

from __future__ import annotations

import os
from collections.abc import Sequence

import pandas as pd

from wheelgp.io import markdown_table, write_csv, write_parquet, write_text


def write_table_files(
    table: pd.DataFrame,
    parquet: str | os.PathLike,
    csv: str | os.PathLike,
    markdown: str | os.PathLike,
    title: str | None = None,
    sort_by: Sequence[str] | None = None,
    floatfmt: str = ".4g",
    footer: str | None = None,
    display: pd.DataFrame | None = None,
) -> None:
    """Write ``table`` as Parquet (the cached value), CSV and a Markdown page.

    ``title`` becomes the Markdown page's heading and ``footer`` a paragraph
    under the table; the rows keep the builder's order unless ``sort_by`` is
    given (builders already return a fixed order). ``display``: the rows as
    the page prints them (e.g. intervals as ``value [low, high]`` cells), in
    the table's order; default the table itself.
    """
    if sort_by:
        table = table.sort_values(list(sort_by), kind="stable", ignore_index=True)
    write_parquet(table, parquet)
    write_csv(table, csv)
    text = markdown_table(table if display is None else display, floatfmt=floatfmt)
    if title:
        text = f"# {title}\n\n{text}"
    if footer:
        text = f"{text.rstrip()}\n\n{footer.strip()}\n"
    write_text(text, markdown)
