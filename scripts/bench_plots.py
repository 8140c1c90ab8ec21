#!/usr/bin/env python
"""Plots of the benchmark data (written by scripts/bench): throughput and speed-ratio Pareto fronts."""

from __future__ import annotations

import json
import sys
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt


def main(folder: str = "benchmarks") -> int:
    root = Path(folder)
    rates = json.loads((root / "throughput.json").read_text())
    degrees = sorted(int(d) for d in rates)
    fig, ax = plt.subplots(figsize=(6.4, 4.0), dpi=100)
    for name in rates[str(degrees[0])]:
        values = [rates[str(d)][name] for d in degrees]
        if all(v for v in values):
            ax.semilogy(degrees, values, "o-", label=name)
    ax.set_xlabel("degree")
    ax.set_ylabel("points per second")
    ax.set_title("Evaluation throughput at 10^6 parameters")
    ax.grid(True, which="both", lw=0.3)
    ax.legend(fontsize=8)
    fig.tight_layout()
    fig.savefig(root / "throughput.png", metadata={"Software": None})
    pareto = json.loads((root / "pareto.json").read_text())
    fig, axes = plt.subplots(1, len(pareto), figsize=(3.2 * len(pareto), 3.6), dpi=100, sharey=True)
    for ax, (sweep, entries) in zip(axes, pareto.items()):
        for family, marker in (("rbcad", "o"), ("OCC", "s"), ("splipy", "^"), ("rhino3dm", "v"), ("geomdl", "x")):
            chosen = [e for e in entries if e["name"].startswith(family)]
            if chosen:
                ax.semilogy([e["poles"] for e in chosen], [e["speed"] - 1 + 1e-10 for e in chosen], marker, label=family, alpha=0.8)
        ax.set_title("full circle" if sweep == "full" else f"{sweep}° arc", fontsize=9)
        ax.set_xlabel("poles")
        ax.grid(True, which="both", lw=0.3)
    axes[0].set_ylabel("speed ratio - 1")
    axes[0].legend(fontsize=7)
    fig.tight_layout()
    fig.savefig(root / "speed_ratio.png", metadata={"Software": None})
    print(f"wrote {root / 'throughput.png'} and {root / 'speed_ratio.png'}")
    return 0


if __name__ == "__main__":
    sys.exit(main(*sys.argv[1:]))
