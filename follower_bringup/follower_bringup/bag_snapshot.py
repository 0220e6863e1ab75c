"""`bag_snapshot`: one picture of a recorded run, panel for panel as the Foxglove layout.

    ros2 run follower_bringup bag_snapshot runs/bag1 --out run.png [--time 12.5]

Camera frame, the detector's annotated frame (Figs. 3-5, drawn by follower_core.detection from
the recorded frame), the top-down path (/odom, and the ground truth in simulation) and desired
against controlled velocity (/cmd_vel, /cmd_vel_controlled, measured /odom twist). For a
machine without the Foxglove app: the same views, from the bag, as a PNG.
"""
from __future__ import annotations

import argparse
import sys
from pathlib import Path
from typing import Any

import numpy as np
from rclpy.serialization import deserialize_message

from follower_bringup.record import message_class

TOPICS = ('/camera/image_raw', '/odom', '/sim/ground_truth/odom', '/sim/ground_truth/ball',
          '/cmd_vel', '/cmd_vel_controlled', '/ball/detection')


def read_bag(bag: Path) -> dict[str, list[tuple[float, Any]]]:
    """{topic: [(bag time s, message)]} of the topics the picture uses."""
    from rosbags.rosbag2 import Reader
    out: dict[str, list[tuple[float, Any]]] = {topic: [] for topic in TOPICS}
    with Reader(bag) as reader:
        connections = [c for c in reader.connections if c.topic in TOPICS]
        classes = {c.id: message_class(c.msgtype) for c in connections}
        for connection, stamp, data in reader.messages(connections=connections):
            out[connection.topic].append(
                (stamp * 1e-9, deserialize_message(bytes(data), classes[connection.id])))
    return out


def _frame(image: Any) -> np.ndarray:
    from follower_core.imaging import image_to_array
    return image_to_array(bytes(image.data), image.height, image.width, image.encoding,
                          image.step)


def snapshot(bag: Path, out: Path, at: float | None = None) -> Path:
    """Draw the picture of ``bag`` (camera frame nearest to ``at`` s, default the middle)."""
    import matplotlib
    matplotlib.use('Agg')
    import matplotlib.pyplot as plt

    from follower_core.detection import BallDetector, DetectorParams, annotate
    data = read_bag(bag)
    frames = data['/camera/image_raw']
    if not frames:
        raise ValueError(f'{bag}: no /camera/image_raw messages')
    start = min(t for messages in data.values() for t, _ in messages)
    at = (frames[0][0] + frames[-1][0]) / 2 if at is None else start + at
    when, image = min(frames, key=lambda item: abs(item[0] - at))
    frame = _frame(image)
    params = DetectorParams()
    annotated = annotate(frame, BallDetector(params).detect(frame), params)

    figure = plt.figure(figsize=(14, 7), dpi=80)
    grid = figure.add_gridspec(2, 3)
    for index, (title, picture) in enumerate((('camera  /camera/image_raw', frame),
                                              ('debug image  /ball/debug_image', annotated))):
        axes = figure.add_subplot(grid[index, 0])
        axes.imshow(picture[:, :, ::-1])
        axes.set_title(f'{title}  (t = {when - start:.1f} s)', fontsize=9)
        axes.axis('off')

    top = figure.add_subplot(grid[:, 1])
    for topic, label, style in (('/odom', 'odometry /odom', '-'),
                                ('/sim/ground_truth/odom', 'ground truth', '--')):
        if data[topic]:
            xy = np.array([(m.pose.pose.position.x, m.pose.pose.position.y)
                           for _, m in data[topic]])
            top.plot(xy[:, 0], xy[:, 1], style, label=label)
    if data['/sim/ground_truth/ball']:
        ball = np.array([(m.point.x, m.point.y) for _, m in data['/sim/ground_truth/ball']])
        top.plot(ball[:, 0], ball[:, 1], ':', color='goldenrod', label='ball (ground truth)')
    top.set_aspect('equal', adjustable='datalim')
    top.set_xlabel('x, m')
    top.set_ylabel('y, m')
    top.set_title('top-down path', fontsize=9)
    top.legend(fontsize=8)
    top.grid(True, alpha=0.3)

    for row, (field, unit) in enumerate((('linear', 'v, m/s'), ('angular', 'omega, rad/s'))):
        axes = figure.add_subplot(grid[row, 2])
        axis = 'x' if field == 'linear' else 'z'
        for topic, label in (('/cmd_vel', 'desired /cmd_vel'),
                             ('/cmd_vel_controlled', 'controlled /cmd_vel_controlled')):
            series = [(t - start, getattr(getattr(m, field), axis)) for t, m in data[topic]]
            if series:
                axes.step(*zip(*series), where='post', label=label)
        measured = [(t - start, getattr(getattr(m.twist.twist, field), axis))
                    for t, m in data['/odom']]
        if measured:
            axes.plot(*zip(*measured), alpha=0.6, linewidth=0.8, label='measured /odom')
        axes.axvline(when - start, color='grey', linewidth=0.8)
        axes.set_ylabel(unit)
        axes.set_xlabel('time, s')
        axes.legend(fontsize=7)
        axes.grid(True, alpha=0.3)
    figure.suptitle(f'{bag.name}: {len(frames)} frames, '
                    f'{sum(len(v) for v in data.values())} messages drawn', fontsize=10)
    figure.tight_layout()
    out.parent.mkdir(parents=True, exist_ok=True)
    figure.savefig(out)
    plt.close(figure)
    return out


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(prog='bag_snapshot', description=__doc__.split('\n\n')[0])
    parser.add_argument('bag', help='a rosbag2 directory (from --bag or record)')
    parser.add_argument('--out', required=True, help='PNG file to write')
    parser.add_argument('--time', type=float, default=None, metavar='SECONDS',
                        help='camera frame at this many s after the bag start (default middle)')
    args = parser.parse_args(sys.argv[1:] if argv is None else argv)
    if not (Path(args.bag) / 'metadata.yaml').is_file():
        parser.error(f'{args.bag}: not a rosbag2 directory (no metadata.yaml)')
    try:
        print(snapshot(Path(args.bag), Path(args.out), args.time))
    except ValueError as error:
        print(f'bag_snapshot: {error}', file=sys.stderr)
        return 1
    return 0


if __name__ == '__main__':
    sys.exit(main())
