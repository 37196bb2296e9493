"""The delay study of docs/network.md: margins, a table and a figure.

Run ``python benchmarks/delay_study.py [OUT.png]`` (default ``docs/figures/delay-margin.png``).
Prints the margins of the edge of the bundled scenario ``delay-margin`` (two thesis arms,
the pacer on the ``to`` side, error gains (-1, -1), pacer_gain 1, pacer_coupling 4) for
``hold`` and ``extrapolate`` at several rates, the margins against pacer_coupling, and the
simulated speed error at 0.9x and 1.1x the 50 Hz margins; draws both.
"""

from __future__ import annotations

import math
import sys
import time
from pathlib import Path

import numpy as np

import syncpath
from syncpath.scenario import bundled
from syncpath.sync import delay_margin as dm

L1, L2 = 2.663667, 1.689115  # the two arms' curve lengths (m)
LOOP = dm.EdgeLoop(error_gains=(-1.0, -1.0), pacer_gain=1.0, pacer_coupling=4.0,
                   slope=L2 / L1, root="to")


def table() -> dict[str, dm.DelayMargin]:
    """Margins at 20, 50 and 100 Hz; returns those at 50 Hz."""
    out = {}
    print(f"continuous (hold): tau = {dm.continuous_margin(LOOP)[0]:.4f} s, "
          f"omega = {dm.continuous_margin(LOOP)[1]:.4f} rad/s")
    for rate in (20.0, 50.0, 100.0):
        for est in ("hold", "extrapolate"):
            t0 = time.perf_counter()
            m = dm.delay_margin(LOOP, est, 1.0 / rate)
            d = m.d_sampled
            s_in = dm.growth_rate(LOOP, est, m.period, math.ceil(0.9 * d - 1e-9))
            s_out = dm.growth_rate(LOOP, est, m.period, math.ceil(1.1 * d - 1e-9))
            print(f"{rate:5.0f} Hz {est:11s} tau_sampled = {m.tau_sampled:.3f} s (d = {d}), "
                  f"sigma(0.9x) = {s_in:+.3f}/s, sigma(1.1x) = {s_out:+.3f}/s "
                  f"[{time.perf_counter() - t0:.1f} s]")
            if rate == 50.0:
                out[est] = m
    fr = dm.EdgeLoop(error_gains=(-1.0, -1.0), pacer_gain=1.0, pacer_coupling=1.0,
                     slope=L2 / L1, root="from")
    tau_f, w_f = dm.continuous_margin(fr)
    print(f"root on the from side (k_c = 1): tau = {tau_f:.4f} s, omega = {w_f}")
    for est in ("hold", "extrapolate"):
        m = dm.delay_margin(fr, est, 0.02)
        print(f"   50 Hz {est:11s} tau_sampled = {m.tau_sampled:.3f} s (d = {m.d_sampled})")
    return out


def sweep(kcs):
    """Continuous and 50 Hz margins against pacer_coupling."""
    rows = []
    for kc in kcs:
        loop = dm.EdgeLoop(error_gains=(-1.0, -1.0), pacer_gain=1.0, pacer_coupling=kc,
                           slope=L2 / L1, root="to")
        h = dm.delay_margin(loop, "hold", 0.02, max_delay=2.0)
        e = dm.delay_margin(loop, "extrapolate", 0.02, max_delay=2.0)
        rows.append((kc, h.tau, h.tau_sampled, e.tau_sampled))
        print(f"k_c = {kc:4.1f}: continuous {h.tau:.3f} s, hold {h.tau_sampled:.3f} s, "
              f"extrapolate {e.tau_sampled:.3f} s")
    return np.array(rows)


def envelopes(margins):
    """Speed error e2 of the bundled scenario at 0.9x and 1.1x the 50 Hz margins."""
    out = {}
    for est, m in margins.items():
        for f in (0.9, 1.1):
            data = bundled.read("delay-margin")
            data["network"]["delay"] = f * m.tau_sampled
            data["network"]["estimator"] = est
            data["simulation"]["t_final"] = 50.0
            res = syncpath.simulate(data)
            e2 = res.signals["sync.arm-pacer.e2"]
            out[(est, f)] = (res.t, e2)
            early = np.abs(e2[(res.t >= 5) & (res.t < 15)]).max()
            late = np.abs(e2[res.t >= 40]).max()
            e1 = res.signals["sync.arm-pacer.e1"][-1]
            print(f"{est:11s} {f}x: |e2| max over [5, 15) s {early:.3e}, over [40, 50] s "
                  f"{late:.3e}, e1 at 50 s {e1:+.3e} m")
    return out


def main(argv: list[str]) -> int:
    out = Path(argv[1]) if len(argv) > 1 else Path("docs/figures/delay-margin.png")
    margins = table()
    rows = sweep([1.5, 2.0, 3.0, 4.0, 6.0, 8.0])
    env = envelopes(margins)
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, (a, b) = plt.subplots(1, 2, figsize=(11, 4))
    kc = np.linspace(0.55, 8.0, 300)
    cont = [dm.continuous_margin(dm.EdgeLoop(pacer_coupling=k))[0] for k in kc]
    a.plot(kc, cont, "k-", label="hold, continuous (quasi-polynomial)")
    a.plot(rows[:, 0], rows[:, 2], "o", label="hold, sampled 50 Hz (exact)")
    a.plot(rows[:, 0], rows[:, 3], "s", label="extrapolate, sampled 50 Hz (exact)")
    a.set_xlabel("pacer_coupling k_c (1/s^2)")
    a.set_ylabel("delay margin (s)")
    a.set_ylim(0, 2.5)
    a.set_title("margin, g = 1, error gains (-1, -1)")
    a.legend(fontsize=8)
    a.grid(alpha=0.3)
    for (est, f), (t, e2) in env.items():
        b.semilogy(t, np.abs(e2) + 1e-12, lw=0.8, color="C0" if est == "hold" else "C1",
                   ls="-" if f == 0.9 else "--", alpha=1.0 if f == 0.9 else 0.7,
                   label=f"{est}, {f}x margin")
    b.set_xlabel("t (s)")
    b.set_ylabel("|e2| (m/s)")
    b.set_ylim(1e-8, 1e1)
    b.set_title("bundled delay-margin scenario, k_c = 4, 50 Hz")
    b.legend(fontsize=8)
    b.grid(alpha=0.3)
    fig.tight_layout()
    out.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(out, dpi=110)
    print(f"wrote {out}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main(sys.argv))
