# Copyright 2026 The placing authors.
# Licensed under the Apache License, Version 2.0.
"""
Score the perception pipeline against the ground truth of the synthetic bags.

    python -m placing_eval.perception.evaluate [--bags bags] [--scenes toolbox ...]
        [--set hope.dz_max=0.008 ...] [--realdata] [--split test] [--count 50]
        [--camera-heights 0.4 0.56] [--hfov 69]

Per scene every frame of the bag goes through one PerceptionPipeline (the temporal filter warms
up over the sequence) and the last frame's scene is scored:

- Surfaces in the horizontal plane, rasterised on a cell_size grid (2 mm): a ground-truth
  surface's visible exposed area is its outline minus its holes, limited to the cells the truth
  camera sees (noise-free ray cast of the truth meshes, inside the image and the depth range;
  films, which pass most rays, do not hide what is under them; bottles do). Its connected
  pieces after an opening of piece_opening (1 cm, drops slivers that no grid normal survives)
  are scored separately: an object on a surface can split it.
- A region's footprint is the set of cells within 0.75 of its point spacing (median
  nearest-neighbour distance) of one of its points: a lattice of points fills it without gaps.
  Its convex outline is not used: it would cover the holes of a non-convex surface.
- A region matches a piece when their IoU >= iou_threshold (0.5) and their heights differ by
  at most height_gate (+ the surface's tolerance for soft surfaces).
- Expected pieces (the recall's denominator): solid surfaces whose piece holds a disk of
  min_piece_width (8 cm, the short side of the smallest object of chapter 4, the 8 x 19 cm box)
  and has at least min_piece_area (8 x 19 cm). Film (seen through), soft (the bag, may or may not
  be found) and smaller solid pieces (can lids, bottle caps) are not expected, but a region on
  them is correct.
- recall = matched expected pieces / expected pieces. precision = correct regions / regions,
  where a region is correct when it matches a piece of any surface or (a fragment) at least
  fragment_share of its footprint lies on the exposed area of one height-compatible surface;
  precision_strict counts IoU matches only. Height error: |region height - surface height| of
  the matched expected pieces.
- Obstacles: ground-truth points are the noise-free first hits of the truth camera's rays on the
  objects (not on the known container) inside the working volume, opaque parts; a point is
  uncovered when no obstacle box holds it. "Zero tolerance" is 1 um (points_tolerance): float32
  rounding of a point lying exactly on a box face. First hits on transparent parts (films,
  bottles) are counted apart: the sensor mostly sees through them.
- Checks: no region on a ball or a toy car; no region on a toolbox's sloped sides; every region
  on a film covers less than film_small_share of the film.

The randomized scenes (placing_eval.perception.random_split) are seen from the split's camera
heights with the depth imagers' field of view unless --camera-heights and --hfov ask for
another cell (a camera mounted low, a depth stream aligned to the colour camera); the rows then
name that geometry. The last printed line is one JSON object (recall, precision,
height_error_mm_median, uncovered_points, scenes, ...). --realdata runs the pipeline on the two
real captures instead (placing_eval.perception.realdata) and prints their regions.
"""

from __future__ import annotations

import argparse
from dataclasses import fields, is_dataclass, replace
import json
import pathlib
import sys
import time

from msg_adapters.bags import organized_clouds
import numpy as np
from placing_common.cell import Cell
from placing_common.resources import data_root
from placing_eval.perception.random_split import DEPTH_HFOV, evaluate_random, SceneGeometry
from placing_eval.perception.realdata_scores import (_print_realdata, evaluate_realdata,
                                                     realdata_coverage)
from placing_eval.perception.scoring import (BESIDE, pool_figures, SceneScore, score_scene,
                                             strict_figures)
from placing_eval.perception.truth_pieces import EvaluationConfig
from placing_eval.sim.errors import SceneBuildError, SimConfigError
from placing_eval.sim.ground_truth import load
from placing_eval.sim.random_scenes import CAMERA_HEIGHTS
from placing_perception.errors import ConfigError
from placing_perception.pipeline import PerceptionConfig, PerceptionPipeline

__all__ = ['REPO_ROOT', 'SCENES', 'bag_clouds', 'apply_overrides', 'truth_cell', 'evaluate_bag',
           'summarise', 'EXPECTED_TEXT', 'JSON_KEYS', 'RANDOM_RUNS', 'thesis_strict', 'main']


REPO_ROOT = data_root()


SCENES = ('toolbox', 'cans', 'pet_food', 'water_bottles', 'boxes', 'semi_filled', 'clutter')


def bag_clouds(path: str | pathlib.Path, limit: int | None = None):
    """Yield the organized clouds (msg_adapters OrganizedCloud) of a bag, at most limit."""
    yield from organized_clouds(path, limit)


def apply_overrides(config, settings) -> object:
    """
    Return a copy of a (nested) frozen config with 'a.b=value' settings applied.

    Values are parsed as JSON where possible (numbers, true / false), True / False as flags,
    else kept as text (a flag or a number given as other text is refused by the config).
    """
    for setting in settings or ():
        path, sep, text = str(setting).partition('=')
        if not sep:
            raise ConfigError(f'a setting is name=value, got {setting!r}')
        try:
            value = json.loads(text)
        except json.JSONDecodeError:
            value = {'True': True, 'False': False}.get(text.strip(), text)
        config = _replace_path(config, path.strip().split('.'), value, setting)
    return config


def _replace_path(config, names: list, value, setting: str):
    if not is_dataclass(config) or names[0] not in {f.name for f in fields(config)}:
        raise ConfigError(f'unknown setting {setting!r}')
    if len(names) == 1:
        return replace(config, **{names[0]: value})
    inner = _replace_path(getattr(config, names[0]), names[1:], value, setting)
    return replace(config, **{names[0]: inner})


def truth_cell(truth) -> Cell:
    """Return the Cell of a recording's ground truth."""
    return Cell(world_frame=truth.world_frame, container=truth.container,
                camera_frame=truth.camera_frame, camera_pose=truth.camera_pose)


def evaluate_bag(bag: str | pathlib.Path, config: PerceptionConfig | None = None,
                 evaluation: EvaluationConfig | None = None,
                 frames: int | None = None) -> tuple[SceneScore, object]:
    """Run a bag's frames through a fresh pipeline; score the last; return (score, result)."""
    config = config if config is not None else PerceptionConfig()
    truth = load(bag)
    pipeline = PerceptionPipeline(config, truth_cell(truth))
    result, totals, count, measured = None, [], 0, None
    for cloud in bag_clouds(bag, frames):
        result = pipeline.process(cloud.xyz, cloud.valid, cloud.stamp_ns, cloud.frame_id)
        totals.append(result.timings_ms['total'])
        measured = cloud.valid.copy() if measured is None else measured | cloud.valid
        count += 1
    if result is None:
        raise ConfigError(f'{bag}: no PointCloud2 message')
    score = score_scene(truth, result.scene, evaluation, config.volume, count,
                        float(np.median(totals)), measured)
    return score, result


def _scene_figures(score: SceneScore) -> dict:
    verdicts = [r.verdict for r in score.regions]
    errors = score.height_errors()
    return {
        'resolution': score.resolution, 'frames': score.frames,
        'expected': len(score.expected), 'matched': len(score.matched),
        'recall': len(score.matched) / len(score.expected) if score.expected else None,
        'regions': len(verdicts), 'match': verdicts.count('match'),
        'fragment': verdicts.count('fragment'), 'false': verdicts.count('false'),
        'precision': ((len(verdicts) - verdicts.count('false')) / len(verdicts)
                      if verdicts else None),
        'height_error_mm_median': float(np.median(errors) * 1e3) if errors else None,
        'height_error_mm_max': float(np.max(errors) * 1e3) if errors else None,
        'truth_points': score.truth_points, 'uncovered_points': score.uncovered_points,
        'uncovered_never_measured': score.uncovered_unmeasured,
        'uncovered_beyond': score.uncovered_by_margin,
        'transparent_points': score.transparent_points,
        'uncovered_transparent_points': score.uncovered_transparent,
        'missed': [p.name for p in score.expected if p.name not in score.piece_matches],
        'false_regions': [f'{r.region_id}@{r.height:.3f}m/{r.on_object or "-"}'
                          for r in score.regions if r.verdict == 'false'],
        'checks': {k: v['passed'] for k, v in score.checks.items()},
        'pipeline_ms_median': score.timing_ms_median,
    }


def summarise(scores) -> dict:
    """Return the overall figures of a list of SceneScores (the JSON line's content)."""
    expected = sum(len(s.expected) for s in scores)
    matched = sum(len(s.matched) for s in scores)
    regions = [r for s in scores for r in s.regions]
    correct = sum(r.verdict != 'false' for r in regions)
    strict = sum(r.verdict == 'match' for r in regions)
    errors = [e for s in scores for e in s.height_errors()]
    checks = {f'{s.scene}/{k}': v['passed'] for s in scores for k, v in s.checks.items()}
    return {
        'recall': matched / expected if expected else None,
        'precision': correct / len(regions) if regions else None,
        'precision_strict': strict / len(regions) if regions else None,
        'height_error_mm_median': float(np.median(errors) * 1e3) if errors else None,
        'height_error_mm_max': float(np.max(errors) * 1e3) if errors else None,
        'uncovered_points': sum(s.uncovered_points for s in scores),
        'uncovered_never_measured': sum(s.uncovered_unmeasured for s in scores),
        'truth_points': sum(s.truth_points for s in scores),
        'uncovered_transparent_points': sum(s.uncovered_transparent for s in scores),
        'transparent_points': sum(s.transparent_points for s in scores),
        'expected_pieces': expected, 'matched_pieces': matched, 'regions': len(regions),
        'checks_passed': all(checks.values()), 'checks': checks,
        'scenes': {s.scene: _scene_figures(s) for s in scores},
    }


EXPECTED_TEXT = (
    "expected = connected pieces (after a 1 cm opening) of a solid surface's visible exposed "
    'area (outline minus holes, seen by the noise-free truth camera) that hold an 8 cm disk and '
    'are >= 8 x 19 cm in area; film, soft and smaller pieces (lids, caps) are not expected but '
    'regions on them are correct; match = IoU >= 0.5 of the region footprint and the piece with '
    "|dh| <= 2 cm; fragment = >= 80 % of a region on one surface's exposed area")


def _print_scene(score: SceneScore) -> None:
    figures = _scene_figures(score)
    print(f'\n== {score.scene} ({score.resolution}, {score.frames} frames, pipeline median '
          f'{score.timing_ms_median:.2f} ms)')
    print(f'  {"piece":<28} {"kind":<6} {"area m2":>8} {"width m":>8} {"exp":>4} '
          f'{"match":>6} {"dh mm":>6}')
    for piece in score.pieces:
        if piece.area < 0.0005 and piece.name not in score.piece_matches:
            continue
        match = score.piece_matches.get(piece.name)
        print(f'  {piece.name:<28} {piece.surface.kind:<6} {piece.area:>8.4f} '
              f'{piece.width:>8.3f} {"yes" if piece.expected else "-":>4} '
              f'{("r" + str(match[0])) if match else "-":>6} '
              f'{(f"{match[1] * 1e3:.1f}") if match else "-":>6}')
    small = sum(1 for p in score.pieces if p.area < 0.0005 and p.name not in score.piece_matches)
    if small:
        print(f'  ({small} pieces under 5 cm^2 not listed)')
    print(f'  {"region":<7} {"height":>7} {"area":>7} {"points":>6} {"verdict":<9} {"IoU":>5} '
          f'{"surface / object":<30}')
    for r in score.regions:
        print(f'  {r.region_id:<7} {r.height:>7.3f} {r.area:>7.4f} {r.points:>6} {r.verdict:<9} '
              f'{r.iou:>5.2f} {r.piece or r.on_object:<30}')
    print(f'  recall {figures["matched"]}/{figures["expected"]}, precision '
          f'{figures["regions"] - figures["false"]}/{figures["regions"]}, uncovered '
          f'{score.uncovered_points}/{score.truth_points} opaque truth points '
          f'({score.uncovered_unmeasured} on pixels never measured; beyond 1/5/10/20 mm: '
          f'{list(score.uncovered_by_margin.values())}), transparent '
          f'{score.uncovered_transparent}/{score.transparent_points}')
    for name, check in score.checks.items():
        print(f'  check {name}: {"ok" if check["passed"] else "FAILED"} ({check["detail"]})')


def _print_table(summary: dict) -> None:
    print(f'\n{"scene":<14} {"res":>8} {"recall":>7} {"prec":>6} {"regions":>7} {"frag":>4} '
          f'{"false":>5} {"dh med":>6} {"dh max":>6} {"uncov":>9} {"transp":>11} {"ms":>6}')
    for name, s in summary['scenes'].items():
        def fmt(value, spec):
            return format(value, spec) if value is not None else '-'
        print(f'{name:<14} {s["resolution"]:>8} {fmt(s["recall"], ".2f"):>7} '
              f'{fmt(s["precision"], ".2f"):>6} {s["regions"]:>7} {s["fragment"]:>4} '
              f'{s["false"]:>5} {fmt(s["height_error_mm_median"], ".1f"):>6} '
              f'{fmt(s["height_error_mm_max"], ".1f"):>6} '
              f'{s["uncovered_points"]:>4}/{s["truth_points"]:<5} '
              f'{s["uncovered_transparent_points"]:>5}/{s["transparent_points"]:<5} '
              f'{s["pipeline_ms_median"]:>6.2f}')


JSON_KEYS = ('test_recall', 'test_precision_strict', 'test_fragments_median', 'test_must_not',
             'test_uncovered_points', 'test_free_blocked', 'test2x_recall',
             'test2x_precision_strict', 'thesis_recall', 'thesis_precision_strict',
             'pcl_table_coverage', 'tum_desk_coverage')


RANDOM_RUNS = ((848, 480, (1.0, 2.0)), (1280, 720, (1.0,)))


def thesis_strict(scores, truths) -> dict:
    """Return pool_figures of the thesis scenes' last frames (scores, their scenes, truths)."""
    return pool_figures([strict_figures(score, scene, truth)
                         for score, (scene, truth) in zip(scores, truths)])


def _fmt(value, spec: str) -> str:
    return format(value, spec) if value is not None else '-'


def _print_side_by_side(rows: dict, real: dict) -> None:
    width = max([18] + [len(name) for name in rows])
    print(f'\n{"strict metrics":<{width}} {"scenes":>6} {"recall":>7} {"prec":>6} {"frag":>5} '
          f'{"must-not":>8} {"uncovered":>14} {"free blocked":>12}')
    for name, r in rows.items():
        print(f'{name:<{width}} {r["scenes"]:>6} {_fmt(r["recall"], ".3f"):>7} '
              f'{_fmt(r["precision_strict"], ".3f"):>6} {_fmt(r["fragments_median"], "g"):>5} '
              f'{r["must_not"]:>8} {r["uncovered_points"]:>6}/{r["truth_points"]:<7} '
              f'{_fmt(r["free_blocked"], ".1%"):>12}')
    for name, r in rows.items():
        if r['free_blocked'] is not None:
            open_floor = (r['free_blocked'] - r['free_blocked_beside_objects']
                          - r['free_blocked_beside_walls'])
            print(f'{name:<{width}} free floor blocked: '
                  f'{r["free_blocked_beside_objects"]:.1%} within {BESIDE * 100:g} cm of an '
                  f'object, {r["free_blocked_beside_walls"]:.1%} of a wall, {open_floor:.1%} '
                  f'farther from both; no stereo camera could show '
                  f'{r["free_unobservable"]:.1%} free')
    print(f'real: PCL table covered {real["pcl_table_coverage"]:.1%} by one region '
          f'({real["pcl_table_inliers"]} plane inliers), TUM desk top '
          f'{real["tum_desk_coverage"]:.1%} ({real["tum_desk_inliers"]}; its largest piece, '
          f'one desk of two: {real["tum_desk_piece_coverage"]:.1%} of '
          f'{real["tum_desk_piece_inliers"]})')
    print('recall: expected pieces (solid, >= 8 cm disk, >= 8 x 19 cm) matched at IoU >= 0.5 and '
          '|dh| <= 2 cm; prec: regions matching a piece of any truth surface (lids and soft tops '
          'included) at IoU >= 0.5, |dh| <= 2 cm; frag: median regions per found piece; '
          'must-not: regions on spheres, lying cylinders, tilted planks, balls, toy cars; free '
          'blocked: visible free floor under a cuboid taller than 2 cm (of which a share lies '
          'behind objects or in stereo shadows at 2 cm, hidden from either imager)')


def main(argv=None) -> int:
    """Run the evaluation; print the per-scene tables, the side-by-side table and the JSON."""
    parser = argparse.ArgumentParser(prog='python -m placing_eval.perception.evaluate',
                                     description=__doc__.strip().splitlines()[0])
    parser.add_argument('--bags', type=pathlib.Path, default=REPO_ROOT / 'bags',
                        help="folder of the bags and their truth (default: the repo's bags/)")
    parser.add_argument('--scenes', nargs='+', default=list(SCENES), metavar='SCENE')
    parser.add_argument('--frames', type=int, default=None,
                        help='use only the first N frames of each bag (default all)')
    parser.add_argument('--set', action='append', default=[], metavar='STAGE.FIELD=VALUE',
                        help='override a PerceptionConfig field, e.g. hope.dz_max=0.008')
    parser.add_argument('--realdata', action='store_true',
                        help='only the real captures of test/data/realdata, with their regions')
    parser.add_argument('--realdata-dir', type=pathlib.Path, default=None,
                        help='folder of the real captures (default: test/data/realdata)')
    parser.add_argument('--split', default='test', choices=('dev', 'test'),
                        help='randomized split to score (default test; tune on dev)')
    parser.add_argument('--count', type=int, default=50,
                        help='randomized scenes per run (default 50)')
    parser.add_argument('--random-frames', type=int, default=2,
                        help='frames rendered per randomized scene (default 2)')
    parser.add_argument('--jobs', type=int, default=2,
                        help='worker processes for the randomized scenes (default 2)')
    parser.add_argument('--no-random', action='store_true',
                        help='skip the randomized scenes (thesis and real captures only)')
    parser.add_argument('--camera-heights', type=float, nargs=2, default=CAMERA_HEIGHTS,
                        metavar=('LOW', 'HIGH'),
                        help='randomized scenes seen from this range of camera heights above '
                        'the floor [m] (default 0.5 1.2; a cell with a low camera: 0.4 0.56)')
    parser.add_argument('--hfov', type=float, default=DEPTH_HFOV, metavar='DEG',
                        help="their depth image's horizontal field of view [deg] (default 87, "
                        'the depth imagers; 69: a stream aligned to the colour camera)')
    parser.add_argument('--quiet', action='store_true', help='only the summary tables and JSON')
    args = parser.parse_args(argv)
    try:
        config = apply_overrides(PerceptionConfig(), args.set)
        geometry = SceneGeometry(tuple(args.camera_heights), args.hfov)
    except (ConfigError, SceneBuildError, SimConfigError, TypeError, ValueError) as err:
        print(f'error: {err}', file=sys.stderr)
        return 2
    if args.realdata:
        data = evaluate_realdata(config, args.realdata_dir)
        _print_realdata(data)
        data['coverage'] = realdata_coverage(config, args.realdata_dir)
        print(json.dumps({'realdata': data, 'settings': args.set}, default=float))
        return 0
    print(EXPECTED_TEXT)
    scores, truths = [], []
    began = time.perf_counter()
    for name in args.scenes:
        bag = args.bags / name
        if not (bag / 'metadata.yaml').is_file():
            print(f'error: no bag at {bag}', file=sys.stderr)
            return 2
        score, result = evaluate_bag(bag, config, frames=args.frames)
        scores.append(score)
        truths.append((result.scene, load(bag)))
        if not args.quiet:
            _print_scene(score)
    summary = summarise(scores)
    summary['settings'] = args.set
    summary['expected_definition'] = EXPECTED_TEXT
    _print_table(summary)
    print(f'thesis: recall {summary["recall"]:.3f}, precision {summary["precision"]:.3f} '
          f'(strict IoU-only {summary["precision_strict"]:.3f}), height error median '
          f'{summary["height_error_mm_median"]:.2f} mm (max {summary["height_error_mm_max"]:.2f}),'
          f' uncovered {summary["uncovered_points"]}/{summary["truth_points"]} opaque truth '
          f'points, checks {"all passed" if summary["checks_passed"] else "FAILED"}; '
          f'{time.perf_counter() - began:.0f} s')
    rows = {'thesis (7 bags)': thesis_strict(scores, truths)}
    runs = {}
    if not args.no_random:
        for width, height, scales in RANDOM_RUNS:
            tick = time.perf_counter()
            results = evaluate_random(config, args.split, args.count, width, height, scales,
                                      args.random_frames, jobs=args.jobs, geometry=geometry)
            for scale, (pooled, items) in results.items():
                name = f'{args.split} {width}x{height} {scale:g}x'
                if not geometry.default:
                    name = f'{args.split} {width}x{height} ({geometry.label()}) {scale:g}x'
                runs[name] = items
                rows[name] = pooled
            print(f'{args.split} {width}x{height} at {", ".join(f"{s:g}x" for s in scales)}: '
                  f'{time.perf_counter() - tick:.0f} s', flush=True)
    real = realdata_coverage(config, args.realdata_dir)
    _print_side_by_side(rows, real)
    one = [item for name, items in runs.items() if name.endswith(' 1x') for item in items]
    two = [item for name, items in runs.items() if name.endswith(' 2x') for item in items]
    test1, test2 = pool_figures(one), pool_figures(two)
    summary['strict'] = rows
    summary['realdata_coverage'] = real
    summary['random_split'] = args.split
    summary['random_geometry'] = {'camera_heights': list(geometry.camera_heights),
                                  'hfov_deg': geometry.hfov_deg}
    print(json.dumps(summary, default=float))
    figures = {
        'test_recall': test1['recall'], 'test_precision_strict': test1['precision_strict'],
        'test_fragments_median': test1['fragments_median'], 'test_must_not': test1['must_not'],
        'test_uncovered_points': test1['uncovered_points'],
        'test_free_blocked': test1['free_blocked'], 'test2x_recall': test2['recall'],
        'test2x_precision_strict': test2['precision_strict'],
        'thesis_recall': rows['thesis (7 bags)']['recall'],
        'thesis_precision_strict': rows['thesis (7 bags)']['precision_strict'],
        'pcl_table_coverage': real['pcl_table_coverage'],
        'tum_desk_coverage': real['tum_desk_coverage']}
    last = {key: figures[key] for key in JSON_KEYS}
    last['tum_desk_piece_coverage'] = real['tum_desk_piece_coverage']
    last['test_free_unobservable'] = test1['free_unobservable']
    print(json.dumps(last))
    return 0


if __name__ == '__main__':
    raise SystemExit(main())
