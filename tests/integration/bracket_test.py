#!/usr/bin/python3
"""bench/family/bracket.py on a tiny generator scene: re-exposed at 0 stops every view's PNG is
its own LDR within one step (the formula is the scene's), at 6 stops the chosen views' exposures
are 1/64 and their PNGs darker, the others and the source scene untouched (hard links are not
written through); the main graph then runs on that scene, and its lighting passes count the
brackets and read the lights from them. With COLMAP_POSE_STUDY, the same capture once more as a
camera leaves it (COLMAP folder, JPEG + EXIF, no candidates for the brackets).

    bracket_test.py IIF WORKDIR [COLMAP_POSE_STUDY]      (exit 77: numpy or OpenImageIO missing)
"""
import hashlib
import json
import os
import shutil
import subprocess
import sys

try:
    import numpy as np
    import OpenImageIO  # noqa: F401 (bracket.py needs it)
except ImportError:
    sys.exit(77)
sys.path.insert(0, os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "..", "bench", "family"))
import bracket  # noqa: E402


def digest(folder):
    h = hashlib.sha256()
    for root, _, files in sorted(os.walk(folder)):
        for f in sorted(files):
            with open(os.path.join(root, f), "rb") as fh:
                h.update(fh.read())
    return h.hexdigest()


def main(iif, work, study=None):
    shutil.rmtree(work, ignore_errors=True)
    scene = os.path.join(work, "tiny")
    subprocess.run([iif, "scene", "make", "--preset", "tiny", "--out", scene, "--quiet"], check=True)
    before = digest(os.path.join(scene, "train"))
    pngs = lambda d: sorted(f for f in os.listdir(os.path.join(d, "train", "Image")) if f.endswith(".png"))
    same = os.path.join(work, "same")
    bracket.bracket(scene, same, every=1, first=0, stops=0)
    for f in pngs(scene):
        a = bracket.read(os.path.join(scene, "train", "Image", f), bracket.oiio.UINT8)[..., :3].astype(int)
        b = bracket.read(os.path.join(same, "train", "Image", f), bracket.oiio.UINT8)[..., :3].astype(int)
        assert np.abs(a - b).max() <= 1, "%s: the re-derived LDR differs from the scene's by %d" % (f, np.abs(a - b).max())
    dark = os.path.join(work, "dark")
    views = bracket.bracket(scene, dark, every=2, first=1, stops=6)
    e0 = np.load(os.path.join(scene, "train", "Image", "cam", "exposure.npy"))
    e1 = np.load(os.path.join(dark, "train", "Image", "cam", "exposure.npy"))
    assert views == list(range(1, len(e0), 2)), views
    for v in range(len(e0)):
        want = e0[v] / 64 if v in views else e0[v]
        assert abs(e1[v] - want) <= 1e-6 * want, "view %d: exposure %g, expected %g" % (v, e1[v], want)
    names = pngs(scene)
    a = bracket.read(os.path.join(scene, "train", "Image", names[1]), bracket.oiio.UINT8).astype(float)
    b = bracket.read(os.path.join(dark, "train", "Image", names[1]), bracket.oiio.UINT8).astype(float)
    assert b.mean() < 0.5 * a.mean(), "the 6-stop view is not darker (%.1f vs %.1f)" % (b.mean(), a.mean())
    assert digest(os.path.join(scene, "train")) == before, "the source scene was written to"

    # The main graph on the bracketed scene (docs/method.md §6.7): the lighting passes see the
    # brackets and read the lights from them, the exposures node looks for the response.
    m = main_graph_metrics(iif, dark, work, "report.json")
    for node in ("crf_lighting", "lighting", "resolve_lighting"):
        assert m.get(node + ".bracket_views") == len(views), "%s: bracket_views %s, expected %d" % (
            node, m.get(node + ".bracket_views"), len(views))
        assert m.get(node + ".bracket_readings", 0) > 0, "%s: no bracket reads a light" % node  # 40 when written
    assert m["exposures.log_exposure_spread"] > 4.0, m["exposures.log_exposure_spread"]  # ln 64 = 4.16
    print("bracket_test: ok (%d views, %d re-exposed; %d readings, response %s)" % (
        len(e0), len(views), m["lighting.bracket_readings"],
        "measured" if m["exposures.determined"] else "not determined"))
    if study:
        as_a_camera_leaves_it(iif, study, dark, work, len(views))
    return 0


def main_graph_metrics(iif, scene, work, report_name):
    """Runs graphs/iif.json on `scene` (one cache under `work`) and returns its report's metrics."""
    report = os.path.join(work, report_name)
    src = os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "..")
    subprocess.run([iif, "run", os.path.join(src, "graphs", "iif.json"), "--set", "scene=" + scene,
                    "--output", "emitter_metrics", "--cache", os.path.join(work, "cache"), "--report", report, "--quiet"],
                   check=True)
    with open(report) as f:
        return json.load(f)["metrics"]


def as_a_camera_leaves_it(iif, study, dark, work, brackets):
    """The same capture as a COLMAP folder of JPEG photos with their exposures in EXIF and no
    candidates for the dark frames (colmap_pose_study photos): the main graph finds the
    exposures, skips the brackets in the fusion and reads the lights from them."""
    photos = os.path.join(work, "photos")
    subprocess.run([study, "photos", dark, photos], check=True)
    m = main_graph_metrics(iif, photos, work, "photos-report.json")
    assert m.get("candidates.bracket_views_skipped") == brackets, m.get("candidates.bracket_views_skipped")
    assert m.get("segments.views_without_candidates") == brackets, m.get("segments.views_without_candidates")
    for node in ("crf_lighting", "lighting", "resolve_lighting"):
        assert m.get(node + ".bracket_views") == brackets, "%s: bracket_views %s from EXIF, expected %d" % (
            node, m.get(node + ".bracket_views"), brackets)
        assert m.get(node + ".bracket_readings", 0) > 0, "%s: no bracket reads a light" % node
    print("bracket_test: ok as JPEG photos (%d brackets from EXIF, no candidates for them; %d readings)" % (
        brackets, m["lighting.bracket_readings"]))


if __name__ == "__main__":
    study = sys.argv[3] if len(sys.argv) > 3 else None  # bench/scene/colmap_pose_study, where benchmarks are built
    sys.exit(main(sys.argv[1], sys.argv[2], study))
