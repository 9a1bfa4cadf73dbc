#!/usr/bin/env python3
"""Scores `asbuilt segment` labels against a foreign case's hand segmentation.

    score_segment.py CASE_DIR SEGMENT_OUT [--json FILE]

CASE_DIR holds merged.laz and segmented/NAME.laz (each a subset of merged.laz's points); SEGMENT_OUT is
the folder `asbuilt segment CASE_DIR/merged.laz --out SEGMENT_OUT` wrote (labelled.las). Points are matched
by their coordinates rounded to 0.1 mm (the files' resolution). Each hand element is paired with the
asbuilt element holding most of its points (girder = girder + railing + lamp codes, pier k = 70 + k,
foundation = 70, terrain = 2); precision = shared / asbuilt element's points, recall = shared / hand
element's points. Note the hand clouds keep vegetation in the pier or footing it touches.
"""
import argparse, json, sys
from pathlib import Path
import numpy as np
import laspy


def keys(path):
    l = laspy.read(path)
    xyz = np.stack([np.round(np.asarray(l.x) * 1e4), np.round(np.asarray(l.y) * 1e4), np.round(np.asarray(l.z) * 1e4)], 1).astype(np.int64)
    return xyz, l


def index_of(ref_sorted, order, q):
    """Row of each q in ref (via the lexicographically sorted view), -1 when absent."""
    rv = ref_sorted.view([("a", np.int64), ("b", np.int64), ("c", np.int64)]).ravel()
    qv = np.ascontiguousarray(q).view([("a", np.int64), ("b", np.int64), ("c", np.int64)]).ravel()
    pos = np.searchsorted(rv, qv)
    pos = np.clip(pos, 0, len(rv) - 1)
    ok = rv[pos] == qv
    return np.where(ok, order[pos], -1)


def asbuilt_element(code):
    if code in (17, 64, 65):
        return "girder"
    if code == 70:
        return "foundation"
    if code > 70:
        return f"pier_{code - 70}"
    if code == 2:
        return "terrain"
    return {3: "low object", 4: "medium object", 5: "high object", 7: "low noise", 18: "high noise", 0: "unclassified"}.get(code, f"code {code}")


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("case")
    ap.add_argument("seg")
    ap.add_argument("--json")
    a = ap.parse_args()
    case, seg = Path(a.case), Path(a.seg)
    mk, _ = keys(case / "merged.laz")
    order = np.lexsort((mk[:, 2], mk[:, 1], mk[:, 0]))
    ms = np.ascontiguousarray(mk[order])
    n = len(mk)
    truth = np.full(n, "", dtype=object)
    for f in sorted((case / "segmented").glob("*.laz")):
        k, _ = keys(f)
        idx = index_of(ms, order, k)
        miss = int((idx < 0).sum())
        if miss:
            print(f"warning: {miss} points of {f.name} not in merged.laz", file=sys.stderr)
        truth[idx[idx >= 0]] = f.stem
    lk, ll = keys(seg / "labelled.las")
    idx = index_of(ms, order, lk)
    pred = np.full(n, "unmatched", dtype=object)
    cls = np.asarray(ll.classification)
    names = np.array([asbuilt_element(int(c)) for c in range(256)], dtype=object)
    pred[idx[idx >= 0]] = names[cls[idx >= 0]]
    rows = []
    found_piers = sorted({p for p in set(pred) if p.startswith("pier_")}, key=lambda s: int(s[5:]))
    hand = sorted({t for t in set(truth) if t}, key=lambda s: (s.rstrip("0123456789_"), int(s.split("_")[1]) if "_" in s else 0))
    used = set()
    for t in hand:
        sel = truth == t
        labs, cnt = np.unique(pred[sel].astype(str), return_counts=True)
        kind = t.split("_")[0]
        cands = [(c, l) for l, c in zip(labs, cnt) if l.split("_")[0] == kind or (kind == "foundation" and l == "foundation")]
        if cands:
            c, l = max(cands)
            used.add(l)
            p_size = int((pred == l).sum())
            prec, rec = c / p_size, c / sel.sum()
        else:
            l, c, prec, rec = "-", 0, 0.0, 0.0
        top = sorted(zip(cnt, labs), reverse=True)[:4]
        rows.append({"hand": t, "points": int(sel.sum()), "asbuilt": l, "shared": int(c), "precision": prec, "recall": rec,
                     "hand_points_went_to": {str(b): int(a) for a, b in top}})
    extra = [p for p in found_piers if p not in used]
    print(f"{'hand':<12} {'points':>8} {'asbuilt':<12} {'precision':>9} {'recall':>8}  where the hand points went")
    for r in rows:
        went = ", ".join(f"{k} {v}" for k, v in r["hand_points_went_to"].items())
        print(f"{r['hand']:<12} {r['points']:>8} {r['asbuilt']:<12} {100 * r['precision']:>8.2f}% {100 * r['recall']:>7.2f}%  {went}")
    print(f"asbuilt piers: {len(found_piers)} (hand: {sum(1 for t in hand if t.startswith('pier_'))}); unpaired: {', '.join(extra) or 'none'}")
    for p in extra:
        sel = pred == p
        labs, cnt = np.unique(truth[sel].astype(str), return_counts=True)
        print(f"  {p}: {int(sel.sum())} points, hand: " + ", ".join(f"{l or 'none'} {c}" for c, l in sorted(zip(cnt, labs), reverse=True)[:3]))
    if a.json:
        Path(a.json).write_text(json.dumps({"elements": rows, "asbuilt_piers": len(found_piers), "unpaired": extra}, indent=1) + "\n")


if __name__ == "__main__":
    main()
