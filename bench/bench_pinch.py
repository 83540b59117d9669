"""Pinch transmission of each hand variant: fingertip force per newton of cable, against body-powered devices.

Virtual work on the fold coordinate s of one finger (rigid links, frictionless joints and cable,
the cam linear in s): a fingertip force F along the unit direction n needs the cable tension

    T = tau_s / (dx/ds) = F (j_s . n) / (dx/ds)      =>      F / T = (dx/ds) / (j_s . n)

with ``j_s = J dtheta/ds`` the fingertip's velocity per unit fold (m, palm frame,
:meth:`HandKinematics.fold_jacobian`) and ``dx/ds`` the finger's cable excursion per unit fold.
This is the model's transmission, an upper bound of a real hand's: joint and cable friction and
the elastic return bands only take force away.

Two figures per variant, for the index finger:

* *along the path*: n along the fingertip's path (``n = j_s / |j_s|``), i.e. ``(dx/ds) / |j_s|``,
  at folds s = 0.25, 0.5, 0.75: the least transmission (every newton of it does work on the
  fold; a force across the path is partly held by the joints' structure, so F / T grows);
* *pinch*: the fold at which the index and thumb tips (their capsules' surfaces) are 20 mm apart,
  a small cylinder pinched between them, n along the index-to-thumb line; the index's
  transmission there, and the thumb's when the thumb's tip moves toward the index (else None).

Published body-powered devices (Smit & Plettenburg 2010): a 15 N pinch needs 33 N of cable in
the best hook and 131 N in the worst hand, i.e. 0.11-0.45 N/N.

``python -m bench.bench_pinch [--json-out FILE]``; :func:`run` returns a dict.
"""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path

import numpy as np

REPO = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(REPO))

from handgrasp_ros.hand.variants import load_variants  # noqa: E402
from handgrasp_ros.kinematics.model import HandKinematics  # noqa: E402

#: Smit & Plettenburg 2010: 15 N pinch / 131 N (worst hand) and / 33 N (best hook) of cable, N/N.
LITERATURE_N_PER_N = (15.0 / 131.0, 15.0 / 33.0)
PINCH_GAP_M = 0.020


def transmission(v) -> dict:
    """The figures of the module docstring for one variant."""
    kin = HandKinematics(v.config)
    index, thumb = v.config.finger("index"), v.config.finger("thumb")
    out: dict = {"variant": v.name, "scale": v.scale, "dx_ds_m": index.cable_excursion}
    for s in (0.25, 0.5, 0.75):
        j = kin.fold_jacobian("index", kin.angles_from_folds(s))
        out[f"path_s{s}"] = index.cable_excursion / float(np.linalg.norm(j))
    gap_prev = None
    for s in np.linspace(0.0, 1.0, 1001):
        q = kin.angles_from_folds(s)
        p = kin.fingertip_positions(q)
        gap = float(np.linalg.norm(p[0] - p[1])) - index.link_radii[-1] - thumb.link_radii[-1]
        if gap <= PINCH_GAP_M or (gap_prev is not None and gap > gap_prev):
            break  # the 20 mm pinch, or the tips' closest approach if they never come that close
        gap_prev = gap
    n = (p[0] - p[1]) / np.linalg.norm(p[0] - p[1])  # index -> thumb
    ji, jt = kin.fold_jacobian("index", q), kin.fold_jacobian("thumb", q)
    out.update({"pinch_s": float(s), "pinch_gap_m": gap,
                "pinch_index": index.cable_excursion / float(ji @ n) if ji @ n > 0 else None,
                "pinch_thumb": thumb.cable_excursion / float(jt @ -n) if jt @ -n > 0 else None})
    return out


def run() -> dict:
    rows = [transmission(v) for v in load_variants()]
    return {"literature_N_per_N": LITERATURE_N_PER_N, "variants": rows}


def format_table(res: dict) -> str:
    def num(v):
        return "-" if v is None else f"{v:.3f}"

    lo, hi = res["literature_N_per_N"]
    lines = [f"index fingertip force per newton of cable, N/N (Smit & Plettenburg 2010: {lo:.2f}-{hi:.2f})",
             f"{'variant':<24} {'dx/ds m':>7} {'path .25':>8} {'path .5':>7} {'path .75':>8} {'pinch s':>7} {'gap mm':>6} "
             f"{'index':>6} {'thumb':>6}"]
    for r in res["variants"]:
        lines.append(f"{r['variant']:<24} {r['dx_ds_m']:>7.4f} {num(r['path_s0.25']):>8} {num(r['path_s0.5']):>7} "
                     f"{num(r['path_s0.75']):>8} {r['pinch_s']:>7.3f} {1e3 * r['pinch_gap_m']:>6.1f} "
                     f"{num(r['pinch_index']):>6} {num(r['pinch_thumb']):>6}")
    return "\n".join(lines)


if __name__ == "__main__":
    ap = argparse.ArgumentParser()
    ap.add_argument("--json-out", type=Path, help="also write the result dict to this file")
    a = ap.parse_args()
    res = run()
    if a.json_out:
        a.json_out.write_text(json.dumps(res))
    print(format_table(res))
