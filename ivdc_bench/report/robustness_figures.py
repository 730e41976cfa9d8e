"""The robustness figures: histograms of the criteria over the samples and utilisation vs each
sampled parameter."""

from __future__ import annotations

import math

import numpy as np

from .labels import BOS_DISP, COS_1, COS_175, DISPLACEMENT_LIMIT_M, RATIO_1_LIMIT_PCT, RATIO_175_LIMIT_PCT
from .plotting import empty_figure, frame, legend_below, new_figure, render_svg

#: Robustness histograms: (column, limit, axis label, the limit's side that passes).
ROBUSTNESS_HISTOGRAMS = (
    ("max_ratio_1_pct", RATIO_1_LIMIT_PCT, f"max ratio at {COS_1} [%]", "below"),
    ("max_ratio_175_pct", RATIO_175_LIMIT_PCT, f"max ratio at {COS_175} [%]", "below"),
    ("min_displacement_m", DISPLACEMENT_LIMIT_M, f"min Y({BOS_DISP}) [m]", "above"),
)
#: Sampled parameters of the robustness study and their axis labels.
ROBUSTNESS_PARAMETERS = (("mu", "road mu [-]"), ("payload_kg", "payload [kg]"),
                         ("cornering_stiffness_scale", "tire cornering-stiffness scale [-]"),
                         ("peak_friction_scale", "tire peak-friction scale [-]"),
                         ("cg_height_offset_m", "CG height offset [m]"))
_PASS_COLOUR, _FAIL_COLOUR = "#0072B2", "#B00020"


def _passed_mask(df):
    if "passed" not in df:
        return np.ones(len(df), bool)
    return df["passed"].map(lambda v: v is True or v == 1 or str(v).lower() == "true").to_numpy(bool)


def _draw_robustness_hist(sample_rows):
    import pandas as pd
    df = frame(sample_rows)
    if df.empty:
        return empty_figure("no robustness samples")
    fig, axes = new_figure(8.0, 3.4, 1, 3, bottom=0.95, wgap=0.55, left=0.6, top=0.75)
    passed = _passed_mask(df)
    for ax, (col, limit, label, _) in zip(axes[0], ROBUSTNESS_HISTOGRAMS):
        v = pd.to_numeric(df[col], errors="coerce").to_numpy(float) if col in df else np.full(len(df), np.nan)
        finite = np.isfinite(v)
        if not finite.any():
            ax.text(0.5, 0.5, "no values", ha="center", va="center", transform=ax.transAxes)
            ax.set_xlabel(label)
            continue
        lo, hi = float(v[finite].min()), float(v[finite].max())
        span = max(hi - lo, 0.05 * max(abs(hi), 1e-6), 1e-6)
        edges = np.linspace(lo - 0.05 * span, hi + 0.05 * span, min(12, max(4, int(finite.sum()) // 2)) + 1)
        groups = [(v[finite & passed], _PASS_COLOUR, "sample passes")]
        if (finite & ~passed).any():
            groups.append((v[finite & ~passed], _FAIL_COLOUR, "sample fails"))
        ax.hist([g[0] for g in groups], bins=edges, stacked=True, color=[g[1] for g in groups],
                label=[g[2] for g in groups], rwidth=0.9)
        unit = "%" if "pct" in col else "m"
        if limit > hi + 2.0 * span or limit < lo - 2.0 * span:
            right = limit > hi
            ax.set_title(f"limit {limit:g} {unit}: off scale " + ("\u2192" if right else "\u2190"),
                         color="#B00020", fontsize=8.5)
        else:
            ax.axvline(limit, color="#B00020", lw=1.3, ls="--", label="limit")
            ax.set_title(f"limit {limit:g} {unit} (dashed)", color="#B00020", fontsize=8.5)
            ax.set_xlim(min(lo - 0.1 * span, limit - 0.1 * span), max(hi + 0.1 * span, limit + 0.1 * span))
        ax.set_xlabel(label)
        ax.yaxis.get_major_locator().set_params(integer=True)
    axes[0, 0].set_ylabel("samples")
    fig.suptitle("Robustness: the FMVSS 126 criteria over the samples (each sample's worst run)")
    legend_below(fig, list(axes[0]), ncols=3)
    return fig


def robustness_histograms(sample_rows) -> str:
    """Histograms over the samples of the largest ratios at COS + 1.00 s / 1.75 s [%] and the
    smallest displacement [m], with the 35 % / 20 % / 1.83 m limits (noted when off scale)."""
    return render_svg(_draw_robustness_hist, "robustness-histograms", sample_rows)


def _draw_robustness_util(sample_rows, ranges, worst):
    import pandas as pd
    df = frame(sample_rows)
    if df.empty:
        return empty_figure("no robustness samples")
    params = [(k, lab) for k, lab in ROBUSTNESS_PARAMETERS if k in df]
    cols = 3
    nrows = max(1, int(math.ceil(len(params) / cols)))
    fig, axes = new_figure(8.0, 0.65 + 1.0 + 2.3 * nrows + 0.6 * (nrows - 1), nrows, cols, sharey=True,
                            bottom=1.0, top=0.65, hgap=0.6, wgap=0.25, left=0.8)
    flat = list(axes.ravel())
    for ax in flat[len(params):]:
        ax.set_visible(False)
    passed = _passed_mask(df)
    util = pd.to_numeric(df["utilisation"], errors="coerce").to_numpy(float)
    worst = set(worst or [])
    ids = df["sample"].tolist() if "sample" in df else list(range(len(df)))
    top = max(1.1, float(np.nanmax(util)) * 1.1 if np.isfinite(util).any() else 1.1)
    for i, (ax, (key, label)) in enumerate(zip(flat, params)):
        x = pd.to_numeric(df[key], errors="coerce").to_numpy(float)
        ax.scatter(x[passed], util[passed], s=22, color=_PASS_COLOUR, label="sample passes", zorder=3)
        if (~passed).any():
            ax.scatter(x[~passed], util[~passed], s=30, marker="X", color=_FAIL_COLOUR, label="sample fails",
                       zorder=4)
        for xi, ui, sid in zip(x, util, ids):
            if sid in worst and math.isfinite(xi) and math.isfinite(ui):
                ax.annotate(str(sid), (xi, ui), xytext=(3, 3), textcoords="offset points", fontsize=7,
                            color="#333333")
        ax.axhline(1.0, color="#B00020", lw=1.2, ls="--", label="at a limit (utilisation 1)")
        rng = (ranges or {}).get(key)
        if rng and len(rng) == 2 and rng[1] > rng[0]:
            pad = 0.04 * (rng[1] - rng[0])
            ax.set_xlim(rng[0] - pad, rng[1] + pad)
        ax.set_xlabel(label)
        if i % cols == 0:
            ax.set_ylabel("utilisation [-]")
    flat[0].set_ylim(0.0, top)
    fig.suptitle("Robustness: utilisation vs each sampled parameter (worst samples numbered)")
    legend_below(fig, flat[:len(params)], ncols=3)
    return fig


def robustness_utilisation(sample_rows, ranges=None, worst=None) -> str:
    """Utilisation (worst criterion / its limit; 1 = at a limit) of every sample vs each sampled
    parameter, small multiples; failing samples marked, the worst samples numbered."""
    return render_svg(_draw_robustness_util, "robustness-utilisation", sample_rows, ranges, worst)
