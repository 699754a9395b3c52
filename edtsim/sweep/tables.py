"""Sweep results as tables (CSV, Parquet, printed or Markdown) and figures (PNG)."""

from __future__ import annotations

import json
import math
from collections.abc import Iterable, Mapping, Sequence
from pathlib import Path
from typing import Any

from edtsim.axes import axes_record, column_label, readable_limits
from edtsim.sweep.spec import OK, FigureSpec, Item, Sweep, flatten

#: beside the sweep figures: title, axis labels and tick labels of each (``plot_figures``)
FIGURES_MANIFEST = "figures.json"


def row(index: int, item: Item, result: Mapping[str, Any], cached: bool) -> dict[str, Any]:
    row: dict[str, Any] = {"point": index}
    row.update(item.columns)
    row.update(
        {
            "status": result["status"],
            "error": result.get("error"),
            "cached": cached,
            "scenario_digest": item.digest,
            "wall_time_s": result.get("wall_time_s"),
        }
    )
    summary = result.get("summary") or {}
    for key, value in flatten(summary).items():
        if key in row and key not in ("scenario_digest",):
            key = f"summary.{key}"  # a summary field named like a point key
        row[key] = value
    return row


def _parquet_safe(df):
    """Object columns holding mixed Python types → text (Parquet needs one type per column)."""
    import pandas as pd  # lazy: optional dependency (the sweep extra)

    out = df.copy()
    for col in out.columns:
        if out[col].dtype != object:
            continue
        kinds = {type(v) for v in out[col] if v is not None and not (isinstance(v, float) and math.isnan(v))}
        if len(kinds) > 1 and not kinds <= {int, float}:
            out[col] = out[col].map(lambda v: None if v is None or (isinstance(v, float) and math.isnan(v)) else str(v))
        elif kinds <= {int, float} and kinds:
            out[col] = pd.to_numeric(out[col])
    return out


def write_table(df, out_dir: str | Path, stem: str = "results") -> tuple[Path, Path]:
    """``OUT/<stem>.csv`` and ``OUT/<stem>.parquet``."""
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    csv_path = out / f"{stem}.csv"
    pq_path = out / f"{stem}.parquet"
    df.to_csv(csv_path, index=False)
    _parquet_safe(df).to_parquet(pq_path, index=False)
    return csv_path, pq_path


def _is_number(v: Any) -> bool:
    return isinstance(v, (int, float)) and not isinstance(v, bool) and math.isfinite(float(v))


def plot_figures(table, figures: Iterable[FigureSpec], out_dir: str | Path, title: str = "") -> list[Path]:
    """One PNG per figure (failed points and missing values skipped); the paths written.

    Axis labels name the column and its unit (:func:`edtsim.axes.column_label` unless the figure
    gives ``xlabel``/``ylabel``); :data:`FIGURES_MANIFEST` lists each figure's title, labels and
    tick labels as drawn.
    """
    import matplotlib  # lazy: optional heavy dependency

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt  # lazy: optional heavy dependency

    out = Path(out_dir)
    paths = []
    manifest: dict[str, Any] = {}
    ok = table[table["status"] == OK] if "status" in table else table
    for spec in figures:
        missing = [c for c in (spec.x, *spec.ys, *([spec.series] if spec.series else [])) if c not in table.columns]
        fig, axes = plt.subplots(len(spec.ys), 1, figsize=(7.0, 3.2 * len(spec.ys)), sharex=True, squeeze=False)
        groups = [(None, ok)] if not spec.series or spec.series not in ok.columns else list(ok.groupby(spec.series))
        for ax, y in zip(axes[:, 0], spec.ys):
            if y in missing or spec.x in missing:
                ax.text(0.5, 0.5, f"no column {y if y in missing else spec.x}", ha="center", transform=ax.transAxes)
            else:
                for key, group in groups:
                    pts = [(a, b) for a, b in zip(group[spec.x], group[y]) if b is not None and _is_number(b)]
                    if all(_is_number(a) for a, _ in pts):
                        pts.sort(key=lambda p: float(p[0]))
                    if not pts:
                        continue
                    xs, ys = zip(*pts)
                    label = None if key is None else f"{spec.series} = {key}"
                    if spec.kind == "scatter":
                        ax.scatter(xs, ys, label=label)
                    else:
                        ax.plot(xs, ys, marker="o", label=label)
                if spec.series and len(groups) > 1:
                    ax.legend(fontsize="small")
            ax.set_ylabel(spec.ylabel if (spec.ylabel and len(spec.ys) == 1) else column_label(y))
            ax.grid(True, alpha=0.3)
            if spec.logx:
                ax.set_xscale("log")
            if spec.logy:
                ax.set_yscale("log")
            readable_limits(ax)
        for ax in axes[:, 0]:
            ax.set_xlabel(spec.xlabel or column_label(spec.x))  # on every axes (manifest); shown at the bottom
        for ax in axes[:-1, 0]:
            ax.xaxis.label.set_visible(False)
        suptitle = spec.title or f"{title} {spec.name}".strip()
        fig.suptitle(suptitle, fontsize="medium")
        fig.tight_layout(rect=(0.0, 0.0, 1.0, 1.0 - 0.25 / fig.get_figheight()))  # room for the title
        path = out / f"{spec.name}.png"
        fig.savefig(path, dpi=110)
        manifest[path.name] = {"title": suptitle, "axes": [axes_record(ax) for ax in axes[:, 0]]}
        plt.close(fig)
        paths.append(path)
    if paths:
        (out / FIGURES_MANIFEST).write_text(json.dumps(manifest, indent=2, ensure_ascii=False) + "\n", encoding="utf-8")
    return paths


def _fmt_cell(v: Any) -> str:
    if v is None or (isinstance(v, float) and math.isnan(v)):
        return ""
    if isinstance(v, bool):
        return "true" if v else "false"
    if isinstance(v, float):
        return f"{v:.5g}"
    text = str(v)
    return text if len(text) <= 60 else text[:57] + "..."


def format_table(table, columns: Sequence[str], markdown: bool = False) -> str:
    """A plain (aligned) or Markdown table of the given columns (those present)."""
    cols = [c for c in columns if c in table.columns]
    cells = [[_fmt_cell(v) for v in row] for row in table[cols].itertuples(index=False, name=None)]
    if markdown:
        esc = [[c.replace("|", "\\|") for c in row] for row in cells]
        lines = ["| " + " | ".join(cols) + " |", "| " + " | ".join("---" for _ in cols) + " |"]
        lines += ["| " + " | ".join(row) + " |" for row in esc]
        return "\n".join(lines) + "\n"
    widths = [max([len(c)] + [len(row[j]) for row in cells]) for j, c in enumerate(cols)]
    lines = ["  ".join(c.ljust(w) for c, w in zip(cols, widths)).rstrip()]
    lines += ["  ".join(v.ljust(w) for v, w in zip(row, widths)).rstrip() for row in cells]
    return "\n".join(lines)


def print_columns(sweep: Sweep) -> list[str]:
    cols = ["point", *sweep.keys, "status"]
    for spec in sweep.figures:
        for c in (*spec.ys,):
            if c not in cols:
                cols.append(c)
    cols += [c for c in sweep.columns if c not in cols]
    return cols
