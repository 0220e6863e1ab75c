"""``calibrate_color``: HSV limits of the ball detector from footage where the ball is shown once.

Thin command line over ``follower_core.color_calibration`` (the rule is documented there).

Examples::

    calibrate_color clip.mp4 --circle 412 230 38            # ball at (412, 230), r 38, frame 0
    calibrate_color clip.mp4 --frame 120 --click            # click the centre, then the edge
    calibrate_color photos/ --labels labels.csv             # every labelled ball of the folder
    calibrate_color 0 --click                               # live camera 0
    calibrate_color clip.mp4 --circle 412 230 38 --visible 0-22,31-50

Writes the detector's parameter YAML (``--output``, the layout of config/ball_detector.yaml), a
mask preview PNG (``--preview``), and prints the detection rate over the footage and with the
brightness changed by -30 % and +30 %. Exit status 2 on bad input, with one line on stderr.
"""
from __future__ import annotations

import argparse
import os
import sys
from pathlib import Path

import cv2
import numpy as np

from follower_core.color_calibration import (Circle, brightness, calibrate, fit_frame_size,
                                             mask_preview, params_yaml, read_frames,
                                             read_label_circles, with_limits)
from follower_core.detection import BallDetector, DetectorParams
from follower_core.tracking import BallTracker

BRIGHTNESS_FACTORS = (0.7, 1.0, 1.3)


def parse_ranges(text: str) -> set[int]:
    """'0-22,31-50' -> frame indices (inclusive ranges)."""
    frames: set[int] = set()
    for part in filter(None, (p.strip() for p in text.split(','))):
        low, _, high = part.partition('-')
        try:
            start, end = int(low), int(high or low)
        except ValueError:
            raise ValueError(f'bad frame range {part!r} (use e.g. 0-22,31-50)') from None
        if end < start:
            raise ValueError(f'bad frame range {part!r}: end before start')
        frames.update(range(start, end + 1))
    return frames


def click_circle(frame: np.ndarray) -> Circle:
    """Ball by two clicks on a window: its centre, then a point on its edge."""
    if not os.environ.get('DISPLAY') and not os.environ.get('WAYLAND_DISPLAY') \
            and sys.platform.startswith('linux'):
        raise ValueError('--click needs a display; give the ball with --circle X Y R instead')
    clicks: list[tuple[int, int]] = []
    window = 'calibrate_color: click the ball centre, then its edge (Esc cancels)'

    def on_mouse(event: int, x: int, y: int, *_: object) -> None:
        if event == cv2.EVENT_LBUTTONDOWN:
            clicks.append((x, y))

    cv2.namedWindow(window)
    cv2.setMouseCallback(window, on_mouse)
    try:
        while len(clicks) < 2:
            shown = frame.copy()
            for point in clicks:
                cv2.circle(shown, point, 3, (0, 0, 255), -1)
            cv2.imshow(window, shown)
            if cv2.waitKey(30) == 27:
                raise ValueError('cancelled')
    finally:
        cv2.destroyWindow(window)
    (cx, cy), (ex, ey) = clicks
    return Circle(float(cx), float(cy), float(np.hypot(ex - cx, ey - cy)))


def build_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(
        prog='calibrate_color', description=__doc__.split('\n')[0],
        formatter_class=argparse.RawDescriptionHelpFormatter,
        epilog='Ball coordinates are pixels of the source frame (before any resizing).')
    parser.add_argument('source', help='image, folder of images, video file or camera index')
    ball = parser.add_mutually_exclusive_group(required=True)
    ball.add_argument('--circle', nargs=3, type=float, metavar=('X', 'Y', 'R'),
                      help='the ball in the calibration frame: centre and radius, px')
    ball.add_argument('--click', action='store_true',
                      help='click the ball in the calibration frame (needs a display)')
    ball.add_argument('--labels', type=Path,
                      help='labels CSV (file,x_min,y_min,x_max,y_max) for a folder source')
    parser.add_argument('--frame', type=int, default=0,
                        help='index of the calibration frame / image (default 0)')
    parser.add_argument('--step', type=int, default=1, help='use every N-th frame (default 1)')
    parser.add_argument('--visible', help='frames where the ball is visible, e.g. 0-22,31-50 '
                        '(rates are then split into visible and hidden frames)')
    parser.add_argument('--hidden', help='frames where the ball is hidden (default: all frames '
                        'not --visible); frames in neither list are left out as uncertain')
    parser.add_argument('--tolerance', type=float, default=0.3,
                        help='fraction s_min and v_min are lowered by (default %(default)s)')
    parser.add_argument('--hue-margin', type=int, default=3,
                        help='hue units added on both sides of the band (default %(default)s)')
    parser.add_argument('--no-track', action='store_true',
                        help='measure video frame by frame, without the tracking the node uses')
    parser.add_argument('--close-radius', type=float, default=DetectorParams.close_radius_px,
                        help='close_radius_px to write (px, default %(default)s)')
    parser.add_argument('--output', type=Path, default=Path('ball_detector_calibrated.yaml'),
                        help='parameter YAML to write (default %(default)s)')
    parser.add_argument('--preview', type=Path,
                        help='mask preview PNG (default: the output path with .png)')
    return parser


def run(args: argparse.Namespace) -> dict:
    """Calibrate, write the YAML and the preview, measure; returns the printed figures."""
    frames = list(read_frames(args.source, args.step))
    names = [name for name, _ in frames]
    height, width = frames[0][1].shape[:2]
    size = fit_frame_size(width, height)
    scale = size[0] / width
    small = [cv2.resize(f, size, interpolation=cv2.INTER_AREA)
             if (f.shape[1], f.shape[0]) != size else f for _, f in frames]
    if any(f.shape[:2] != frames[0][1].shape[:2] for _, f in frames):
        raise ValueError('all frames must have the same size (calibrate one camera at a time)')
    if args.labels is not None:
        circles = read_label_circles(args.labels)
        examples = [(small[i], Circle(c.x * scale, c.y * scale, c.radius * scale))
                    for i, name in enumerate(names) for c in circles.get(name, [])]
        if not examples:
            raise ValueError(f'no labelled ball of {args.labels} matches a file of {args.source}')
    else:
        if not 0 <= args.frame < len(frames):
            raise ValueError(f'--frame {args.frame} is outside 0..{len(frames) - 1}')
        circle = (click_circle(frames[args.frame][1]) if args.click
                  else Circle(*args.circle))
        examples = [(small[args.frame], Circle(circle.x * scale, circle.y * scale,
                                               circle.radius * scale))]
    limits = calibrate(examples, args.tolerance, args.hue_margin)
    params = with_limits(DetectorParams(close_radius_px=args.close_radius,
                                        frame_width=size[0], frame_height=size[1]), limits)
    visible = parse_ranges(args.visible) if args.visible else None
    if args.hidden and visible is None:
        raise ValueError('--hidden needs --visible')
    hidden_set = parse_ranges(args.hidden) if args.hidden else None
    if hidden_set is not None and hidden_set & visible:
        raise ValueError('a frame cannot be both --visible and --hidden')

    def is_hidden(index: int) -> bool:
        return index not in visible if hidden_set is None else index in hidden_set
    report: dict = {'limits': limits, 'frames': len(small), 'frame_size': list(size),
                    'rates': {}}
    print(f'calibrate_color: {len(examples)} example(s) of the ball, {len(small)} frame(s) '
          f'at {size[0]}x{size[1]}')
    print(f'  HSV limits: h {limits["h_min"]}..{limits["h_max"]}'
          f'{" (wraps around 180)" if limits["h_min"] > limits["h_max"] else ""}, '
          f's {limits["s_min"]}..255, v {limits["v_min"]}..255')
    detector = BallDetector(params)
    # Video is measured as the node sees it: tracked over consecutive frames.
    video = not Path(args.source).is_dir() and Path(args.source).suffix.lower() not in (
        '.jpg', '.jpeg', '.png', '.bmp', '.tif', '.tiff', '.webp')
    track = video and not args.no_track and args.step == 1
    report['tracked'] = track
    for factor in BRIGHTNESS_FACTORS:
        find = BallTracker(detector).update if track else detector.detect
        found = [find(brightness(f, factor) if factor != 1.0 else f) is not None
                 for f in small]
        label = {0.7: 'brightness -30 %', 1.0: 'as recorded', 1.3: 'brightness +30 %'}[factor]
        if visible is None:
            rate = sum(found) / len(found)
            report['rates'][str(factor)] = {'detection_rate': rate}
            print(f'  {label:17s}: ball found in {sum(found)}/{len(found)} frames ({rate:.1%})')
        else:
            seen = [ok for i, ok in enumerate(found) if i * args.step in visible]
            hidden = [ok for i, ok in enumerate(found) if is_hidden(i * args.step)]
            if factor == 1.0:
                report['found_hidden_frames'] = [i * args.step for i, ok in enumerate(found)
                                                 if ok and is_hidden(i * args.step)]
            rate = sum(seen) / len(seen) if seen else float('nan')
            report['rates'][str(factor)] = {'visible': len(seen), 'found_visible': sum(seen),
                                            'hidden': len(hidden),
                                            'found_hidden': sum(hidden)}
            print(f'  {label:17s}: found in {sum(seen)}/{len(seen)} frames with the ball '
                  f'visible ({rate:.1%}), in {sum(hidden)}/{len(hidden)} where it is hidden')
    note = (f'HSV limits calibrated from {len(examples)} example(s) in {args.source}; frames '
            f'{size[0]}x{size[1]}.')
    args.output.parent.mkdir(parents=True, exist_ok=True)
    args.output.write_text(params_yaml(params, note=note))
    preview_path = args.preview or args.output.with_suffix('.png')
    preview_path.parent.mkdir(parents=True, exist_ok=True)
    preview_index = args.frame if args.labels is None else names.index(
        next(n for n in names if read_label_circles(args.labels).get(n)))
    cv2.imwrite(str(preview_path), mask_preview(small[preview_index], params))
    print(f'  wrote {args.output} and the mask preview {preview_path}')
    if report.get('found_hidden_frames'):
        print(f'  ball reported in frames labelled hidden: {report["found_hidden_frames"]}')
    return report


def main(argv: list[str] | None = None) -> None:
    args = build_parser().parse_args(argv)
    try:
        run(args)
    except (ValueError, OSError) as exc:
        print(f'calibrate_color: error: {exc}', file=sys.stderr)
        sys.exit(2)


if __name__ == '__main__':
    main()
