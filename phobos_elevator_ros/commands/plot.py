"""`phobos-elevator plot BAG --out DIR`: the figures of `simulate`, drawn from a bag.

And scene.png, the scene drawn from the recorded /elevator/markers alone (`scene_plot`).

DIR may exist (its figures are replaced); it is checked as `outputs.check_output_path` says, and
BAG as `bag.layout.open_bag` says (closed, every chunk intact), before anything is drawn.
"""

from pathlib import Path
from types import SimpleNamespace


def handle(args) -> int:
    from .. import plotting
    from ..bag.summary import bag_summary, read_run
    from ..outputs import check_output_path, MIN_FREE_BYTES
    check_output_path(args.out, '--out', MIN_FREE_BYTES, 'the figures need', non_empty=None)
    run = read_run(args.bag)
    result = SimpleNamespace(series=run['series'], envelope={}, scenario=run['scenario'],
                             summary=bag_summary(args.bag, run), probe=None, nodes=run['nodes'])
    for path in plotting.write_figures(result, args.out):
        print(path)
    from .. import scene_plot
    print(scene_plot.plot_scene(args.bag, Path(args.out) / 'scene.png')[0])
    return 0


def register(parser) -> None:
    parser.add_argument('bag', type=Path, metavar='BAG')
    parser.add_argument('--out', type=Path, required=True, metavar='DIR')
    parser.set_defaults(func=handle)
