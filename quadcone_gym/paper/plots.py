"""The six figures of the paper reproduction, drawn with matplotlib (imported only by `_pyplot`)."""

from __future__ import annotations

import math
from collections.abc import Callable
from typing import Any

import numpy as np

FIGURE_FILES: dict[str, str] = {
    "fig10": "fig10_hover_rotor_rates.png",
    "fig11": "fig11_fault_hover_cone_rate.png",
    "fig12": "fig12_vertical_acceleration_psd.png",
    "fig13": "fig13_oscillation_power.png",
    "fig14": "fig14_pareto_frontier.png",
    "fig15": "fig15_admissible_region.png",
}


def _pyplot() -> Any:
    try:
        import matplotlib
    except ImportError as exc:  # pragma: no cover - depends on the environment
        raise ImportError("quadcone_gym.paper needs matplotlib to draw the figures: "
                          "pip install matplotlib (or quadcone-gym[train]); --no-figures skips them") from exc
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    return plt


def _plot_fig10(plt: Any, d: dict[str, Any]) -> Any:
    fig, ax = plt.subplots(figsize=(6.0, 4.0))
    ax.plot(d["phi_curve"], d["w13_curve"], color="tab:blue", label=r"$\varpi_1 = \varpi_3$, eq. 28")
    ax.plot(d["phi_curve"], d["w24_curve"], color="tab:red", label=r"$\varpi_2 = \varpi_4$, eq. 29")
    ax.plot(d["phi"], d["w13"], "*", color="tab:blue", ms=10,
            label=r"simulator: $a_z = 0$ ($\varpi_1, \varpi_3$)")
    ax.plot(d["phi"], d["w24"], "*", color="tab:red", ms=10,
            label=r"simulator: $a_z = 0$ ($\varpi_2, \varpi_4$)")
    ax.axvline(math.pi / 4, color="gray", ls="--", lw=1, label=r"$\phi = \pi/4$ (asymptote)")
    ax.set_ylim(0.0, 1.3 * float(np.max(d["w24"])))
    ax.set_xlim(0.0, math.pi / 4 * 1.04)
    ax.set_xlabel(r"cone angle $\phi$ [rad]")
    ax.set_ylabel(r"rotor-motor rate $\varpi$ [rad/s]")
    ax.set_title(f"Fig. 10: symmetric hover (max $|a_z|$ = {np.max(d['abs_az']):.1e} m/s²)")
    ax.legend(fontsize=8, loc="upper left")
    ax.grid(alpha=0.3)
    return fig


def _plot_fig11(plt: Any, d: dict[str, Any]) -> Any:
    fig, (ax, ax2) = plt.subplots(2, 1, figsize=(6.0, 5.0), sharex=True, height_ratios=[3, 1])
    ax.plot(d["phi_curve"], d["rate_curve"], color="tab:blue", label=r"$\dot\theta_c$, eq. 32-33")
    ax.plot(d["phi"], d["found"], "o", mfc="none", color="tab:red", label="simulator search")
    ax.set_ylabel(r"cone-motor rate $\dot\theta_c$ [rad/s]")
    ax.set_title(r"Fig. 11: fault-tolerant hover, $\varpi_i = 0$")
    ax.legend(fontsize=8)
    ax.grid(alpha=0.3)
    ax2.plot(d["phi"], d["rel_error"], "o-", color="tab:red", ms=4)
    ax2.axhline(0.0, color="gray", lw=0.8)
    ax2.set_ylabel("relative error")
    ax2.set_xlabel(r"cone angle $\phi$ [rad]")
    ax2.grid(alpha=0.3)
    ax2.ticklabel_format(axis="y", style="sci", scilimits=(0, 0))
    fig.tight_layout()
    return fig


def _plot_fig12(plt: Any, d: dict[str, Any], window: float = 0.1) -> Any:
    fig, (ax, ax2) = plt.subplots(2, 1, figsize=(6.0, 6.0))
    n = int(round(window / d["dt"]))
    amp = d["amplitude_closed_form"]
    ax.plot(d["t"][:n], d["az"][:n], color="tab:blue", lw=1.2,
            label=rf"simulator $a_z$, $\dot\theta_c$ = {d['cone_rate']:.2f} rad/s")
    ax.axhline(amp, color="tab:red", ls="--", lw=1, label=r"$\pm g\,\tan^2\phi$")
    ax.axhline(-amp, color="tab:red", ls="--", lw=1)
    ax.set_xlabel("time [s]")
    ax.set_ylabel("vertical acceleration [m/s²]")
    ax.set_title(rf"Fig. 12a: fault hover, $\phi$ = {d['phi']:.4f} rad (first {window:g} s)")
    ax.legend(fontsize=8, loc="upper right")
    ax.grid(alpha=0.3)
    sel = d["freqs"] <= 200.0
    ax2.semilogy(d["freqs"][sel], np.maximum(d["psd"][sel], 1e-12), color="tab:blue", lw=1)
    ax2.plot([d["peak_hz"]], [d["peak_psd"]], "v", color="tab:red", ms=8,
             label=f"peak {d['peak_hz']:.3f} Hz")
    ax2.axvline(d["expected_hz"], color="tab:green", ls="--", lw=1,
                label=rf"$\dot\theta_c/2\pi$ = {d['expected_hz']:.3f} Hz")
    ax2.set_ylim(max(1e-12, float(d["peak_psd"]) * 1e-9), float(d["peak_psd"]) * 10)
    ax2.set_xlabel("frequency [Hz]")
    ax2.set_ylabel(r"PSD of $a_z$ [(m/s²)²/Hz]")
    ax2.set_title(f"Fig. 12b: power spectral density ({d['duration']:g} s record, Hann window)")
    ax2.legend(fontsize=8)
    ax2.grid(alpha=0.3)
    fig.tight_layout()
    return fig


def _plot_fig13(plt: Any, d: dict[str, Any]) -> Any:
    fig, ax = plt.subplots(figsize=(6.0, 4.0))
    ax.plot(d["rate_curve"], d["power_curve"], color="tab:blue",
            label=r"$(g\,\tan^2\phi)^2$ against $\dot\theta_c(\phi)$")
    ax.plot(d["rate"], d["power"], "o", mfc="none", color="tab:red", label="simulator")
    for phi, x, y in zip(d["phi"], d["rate"], d["power"], strict=True):
        if phi < 0.2:  # the low-φ points crowd together near zero power
            continue
        ax.annotate(f"{phi:.2f}", (x, y), textcoords="offset points", xytext=(-6, 6), fontsize=7)
    ax.set_xlabel(r"cone-motor rate $\dot\theta_c$ [rad/s]")
    ax.set_ylabel("oscillation power [(m/s²)²]")
    ax.set_title(r"Fig. 13: power of the $a_z$ oscillation (labels: $\phi$ [rad])")
    ax.legend(fontsize=8, loc="upper left")
    ax.grid(alpha=0.3)
    return fig


def _plot_fig14(plt: Any, d: dict[str, Any]) -> Any:
    fig, ax = plt.subplots(figsize=(6.0, 4.0))
    ax.plot(d["minus_range_curve"], d["centripetal_force_curve"], color="gray", lw=1,
            label=r"$(-R(\phi), F_C(\phi))$, $\phi \in [0, \pi/4]$")
    sc = ax.scatter(d["minus_range"], d["centripetal_force"], c=d["mu"] / d["mu_zero"], cmap="viridis",
                    zorder=3, label="argmin of eq. 36")
    fig.colorbar(sc, ax=ax, label=r"$\mu / \mu_0$")
    ax.set_xlabel(r"$-R$ (negative range) [m]")
    ax.set_ylabel(r"centripetal force $F_C$ [N]")
    ax.set_title("Fig. 14: Pareto frontier (weighted sum)")
    ax.legend(fontsize=8)
    ax.grid(alpha=0.3)
    return fig


def _plot_fig15(plt: Any, d: dict[str, Any]) -> Any:
    from matplotlib.colors import ListedColormap

    fig, (ax, ax2) = plt.subplots(1, 2, figsize=(10.0, 4.4), width_ratios=[2, 1])
    shade = ListedColormap(["white", "#9ecae1"])
    panels = ((ax, d["theta_axis"], d["normal_mask"]), (ax2, d["zoom_theta_axis"], d["zoom_normal_mask"]))
    for a, th, mask in panels:
        a.pcolormesh(th, d["varpi_axis"], mask.astype(float), cmap=shade, vmin=0, vmax=1, shading="nearest",
                     rasterized=True)
        loss = d["loss_mask"] if a is ax else None
        if loss is not None:
            th_l = d["theta_axis"][loss]
            a.plot([th_l.min(), th_l.max()], [0.0, 0.0], color="#3182bd", lw=5, solid_capstyle="butt",
                   label=r"eq. 37, loss in thrust ($\varpi = 0$, $\dot\theta \geq 0$)")
        b = d["healthy_boundary"]
        a.plot(np.r_[b[:, 0], b[:1, 0]], np.r_[b[:, 1], b[:1, 1]], color="k", lw=1.2,
               label="env action range, healthy")
        a.plot(d["env_healthy"][:, 0], d["env_healthy"][:, 1], ".", color="k", ms=3,
               label="env applied rates (sampled actions)")
        if a is ax:
            f = d["failed_segment"]
            a.plot(f[:, 0], f[:, 1] + 0.012 * d["varpi_axis"][-1], color="tab:orange", lw=2,
                   label=r"env action range, rotors failed (drawn just above $\varpi = 0$)")
            a.plot(d["env_failed"][:, 0], d["env_failed"][:, 1], "|", color="tab:orange", ms=10)
            a.plot(*d["fault_hover_point"], "D", color="tab:red", ms=7,
                   label=rf"fault hover $\dot\theta_c$ = {d['fault_hover_point'][0]:.1f} rad/s")
        hp = d["hover_points"]
        a.plot(hp[:, 0], hp[:, 1], "*", color="tab:red", ms=11, label=r"hover $\varpi$ of eq. 28-29")
        a.set_xlabel(r"cone-motor rate $\dot\theta$ [rad/s]")
        a.grid(alpha=0.3)
    ax.fill_between([], [], color="#9ecae1", label=r"eq. 37, normal mode ($\varpi \geq 10|\dot\theta|$)")
    ax.set_ylabel(r"rotor-motor rate $\varpi$ [rad/s]")
    ax.set_title(rf"Fig. 15: admissible inputs, $\phi$ = {d['phi']:.4f} rad")
    ax.legend(fontsize=7, loc="upper right")
    ax2.set_title("normal mode (zoom)")
    fig.tight_layout()
    return fig


_PLOTTERS: dict[str, Callable[[Any, dict[str, Any]], Any]] = {
    "fig10": _plot_fig10, "fig11": _plot_fig11, "fig12": _plot_fig12,
    "fig13": _plot_fig13, "fig14": _plot_fig14, "fig15": _plot_fig15,
}
