"""The package's layers, read from its source with `ast` (nothing is imported).

Every `import` and `from ... import` of every module is an edge of the package's import graph,
marked module level (run when the module is imported: at the top, in a class body, under an
`if` or `try`) or function level (run only when the function is called). The rules:
- no import cycle among the package's modules, through imports of either kind: a function-level
  import that closes a loop is a cycle too (it only defers the loop to the first call); and
  none between its layers (sub-packages and top-level modules);
- `core/` imports nothing of the package outside `core/` and nothing of ROS, at any level;
- `interfaces.py` (the topic contract) imports nothing of ROS, at any level;
- `bag/` (storage) imports nothing of `nodes/` (the ROS side) and no ROS transport;
- `bag/` and `commands/` reach ROS only from inside functions: no chain of module-level
  imports leads from them to rclpy or a ROS message package, so that the bag tools and the
  CLI work where rclpy is absent;
- no file name (but `__init__.py`, `__main__.py`) in two layers: the package's sub-packages and
  top-level modules, and the tools beside it (`validation/`, `bench/`), so that a name says
  which module it is.
"""

import ast
from dataclasses import dataclass
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
PACKAGE = ROOT / 'phobos_elevator_ros'
TOOLS = (ROOT / 'validation', ROOT / 'bench')      # beside the package, each one layer
# ROS distributions the package may import; message packages by their suffix
ROS_PACKAGES = frozenset({'rclpy', 'rosidl_runtime_py', 'rosidl_parser', 'rpyutils',
                          'ament_index_python', 'launch', 'launch_ros', 'rosbag2_py'})
ROS_SUFFIXES = ('_msgs', '_srvs', '_interfaces')


@dataclass(frozen=True)
class Edge:
    source: str          # importing module, e.g. 'phobos_elevator_ros.nodes.graph'
    target: str          # a package module, or an outside top-level name ('rclpy')
    line: int
    module_level: bool

    def __str__(self):
        level = 'module level' if self.module_level else 'in a function'
        return f'{self.source} -> {self.target} (line {self.line}, {level})'


def is_ros(name: str) -> bool:
    top = name.split('.')[0]
    return top in ROS_PACKAGES or top.endswith(ROS_SUFFIXES)


def modules(root: Path) -> dict:
    """{dotted module name: path} of every module of the package at `root`."""
    found = {}
    for path in sorted(root.rglob('*.py')):
        parts = path.relative_to(root.parent).with_suffix('').parts
        found['.'.join(parts[:-1] if parts[-1] == '__init__' else parts)] = path
    return found


def _targets(node, name: str, is_package: bool, known) -> list:
    """Return the modules an import statement in module `name` names."""
    if isinstance(node, ast.Import):
        return [_resolve(alias.name, known) for alias in node.names]
    if node.level:
        base = name.split('.')
        base = base[:len(base) - node.level + (1 if is_package else 0)]
        origin = '.'.join(base + ([node.module] if node.module else []))
    else:
        origin = node.module
    if origin not in known:
        return [_resolve(origin, known)]
    # `from pkg import sub`: the submodule if there is one, else pkg itself
    return [f'{origin}.{a.name}' if f'{origin}.{a.name}' in known else origin
            for a in node.names]


def _resolve(name: str, known) -> str:
    """Return a package module as named, else the outside distribution's top-level name."""
    while name and name not in known:
        if '.' not in name:
            return name
        name = name.rsplit('.', 1)[0]
    return name


def import_graph(root: Path = PACKAGE) -> list[Edge]:
    """Every import of the package at `root`, as edges."""
    known = modules(root)
    edges = []
    for name, path in known.items():
        tree = ast.parse(path.read_text(), filename=str(path))
        is_package = path.name == '__init__.py'

        def visit(node, in_function):
            for child in ast.iter_child_nodes(node):
                if isinstance(child, (ast.Import, ast.ImportFrom)):
                    targets = dict.fromkeys(_targets(child, name, is_package, known))
                    edges.extend(Edge(name, target, child.lineno, not in_function)
                                 for target in targets)
                visit(child, in_function or isinstance(
                    child, (ast.FunctionDef, ast.AsyncFunctionDef, ast.Lambda)))
        visit(tree, False)
    return edges


def find_cycle(edges) -> list[str] | None:
    """Return a cycle of imports of either kind among package modules ([a, b, ..., a]) or None."""
    inside = {e.source for e in edges}
    graph = {}
    for e in edges:
        if e.target in inside and e.target != e.source:
            graph.setdefault(e.source, set()).add(e.target)
    state = {}                 # module -> 'open' while on the DFS path, 'done' after

    def dfs(node, path):
        state[node] = 'open'
        path.append(node)
        for nxt in sorted(graph.get(node, ())):
            if state.get(nxt) == 'open':
                return path[path.index(nxt):] + [nxt]
            if nxt not in state:
                cycle = dfs(nxt, path)
                if cycle:
                    return cycle
        path.pop()
        state[node] = 'done'
        return None

    for start in sorted(graph):
        if start not in state:
            cycle = dfs(start, [])
            if cycle:
                return cycle
    return None


def ros_chains(edges, sources) -> list[str]:
    """For each module of `sources`: a chain of module-level imports that reaches ROS."""
    by_source = {}
    for e in edges:
        if e.module_level:
            by_source.setdefault(e.source, []).append(e)
    found = []
    for source in sorted(sources):
        seen, frontier = {source}, [[source]]
        while frontier:                       # breadth first: the shortest chain
            chain = frontier.pop(0)
            hit = next((e for e in by_source.get(chain[-1], ()) if is_ros(e.target)), None)
            if hit is not None:
                found.append(' -> '.join(chain + [f'{hit.target} (line {hit.line})']))
                break
            for e in by_source.get(chain[-1], ()):
                if e.target in by_source and e.target not in seen:
                    seen.add(e.target)
                    frontier.append(chain + [e.target])
    return found


def _in(layer: str, module: str) -> bool:
    return module == layer or module.startswith(layer + '.')


EDGES = import_graph()
NAMES = set(modules(PACKAGE))


def _edges(source, target):
    return [e for e in EDGES if e.source == f'phobos_elevator_ros.{source}' and
            e.target == f'phobos_elevator_ros.{target}']


def test_the_graph_sees_the_package_s_modules_and_both_kinds_of_import():
    assert {'phobos_elevator_ros.interfaces', 'phobos_elevator_ros.nodes.graph',
            'phobos_elevator_ros.core.scenario', 'phobos_elevator_ros.bag.writer'} <= NAMES
    assert [e.module_level for e in _edges('nodes.graph', 'nodes.qos')] == [True]
    assert {e.module_level for e in _edges('commands.launch', 'nodes.graph')} == {False}


def test_no_import_cycle_among_the_package_s_modules():
    cycle = find_cycle(EDGES)
    assert cycle is None, 'import cycle: ' + ' -> '.join(cycle)


def _outside_core(module_level_only: bool) -> list[str]:
    core = 'phobos_elevator_ros.core'
    return [str(e) for e in EDGES if _in(core, e.source) and (
        is_ros(e.target) or (e.target in NAMES and not _in(core, e.target) and (
            e.module_level or not module_level_only)))]


def test_core_imports_nothing_of_ros_and_nothing_outside_core_at_module_level():
    bad = _outside_core(module_level_only=True)
    assert not bad, 'core/ imports outside core/:\n' + '\n'.join(bad)


def test_core_imports_nothing_outside_core_even_in_functions():
    bad = _outside_core(module_level_only=False)
    assert not bad, 'core/ imports outside core/:\n' + '\n'.join(bad)


def test_the_topic_contract_imports_nothing_of_ros():
    bad = [str(e) for e in EDGES
           if e.source == 'phobos_elevator_ros.interfaces' and is_ros(e.target)]
    assert not bad, 'interfaces.py imports ROS:\n' + '\n'.join(bad)


def test_bag_tools_and_commands_reach_ros_only_from_inside_functions():
    layers = ('phobos_elevator_ros.bag', 'phobos_elevator_ros.commands')
    chains = ros_chains(EDGES, [m for m in NAMES if any(_in(layer, m) for layer in layers)])
    assert not chains, 'module-level imports reaching ROS:\n' + '\n'.join(chains)


def test_the_checks_find_a_cycle_and_a_ros_import_planted_in_a_package(tmp_path):
    root = tmp_path / 'pkg'
    (root / 'sub').mkdir(parents=True)
    (root / '__init__.py').write_text('')
    (root / 'sub' / '__init__.py').write_text('from . import b\n')
    (root / 'a.py').write_text('import os\n\ndef f():\n    from pkg import b\n')
    (root / 'sub' / 'b.py').write_text('from .. import c\n')
    (root / 'c.py').write_text('from .sub.b import x\nimport rclpy.qos\n')
    edges = import_graph(root)
    assert Edge('pkg.a', 'pkg', 4, False) in edges                    # `pkg.b` is not a module
    assert Edge('pkg.sub', 'pkg.sub.b', 1, True) in edges
    assert find_cycle(edges) == ['pkg.c', 'pkg.sub.b', 'pkg.c']
    assert ros_chains(edges, ['pkg.sub']) == ['pkg.sub -> pkg.sub.b -> pkg.c -> rclpy (line 2)']
    assert ros_chains(edges, ['pkg.a']) == []


def test_a_cycle_closed_by_a_function_level_import_is_found(tmp_path):
    root = tmp_path / 'pkg'
    (root / 'model').mkdir(parents=True)
    (root / '__init__.py').write_text('')
    (root / 'model' / '__init__.py').write_text('')
    # the dispatcher shape: run() picks a model inside the function, the model imports run
    (root / 'run.py').write_text('import math\n\n\ndef run():\n    from .model import lumped\n')
    (root / 'model' / 'lumped.py').write_text('from ..run import math\n')
    edges = import_graph(root)
    assert Edge('pkg.run', 'pkg.model.lumped', 5, False) in edges
    assert find_cycle(edges) == ['pkg.model.lumped', 'pkg.run', 'pkg.model.lumped']
    (root / 'model' / 'lumped.py').write_text('import math\n')    # the loop opened
    assert find_cycle(import_graph(root)) is None


def test_bag_storage_imports_nothing_of_ros_nor_of_the_nodes_at_any_level():
    # storage apart from transport: the player is in nodes/; ament_index_python only finds the
    # message definitions' files (bag/types.py) and speaks no DDS
    bag = 'phobos_elevator_ros.bag'
    bad = [str(e) for e in EDGES if _in(bag, e.source) and (
        (is_ros(e.target) and e.target != 'ament_index_python') or
        _in('phobos_elevator_ros.nodes', e.target))]
    assert not bad, 'bag/ (storage) imports the ROS side:\n' + '\n'.join(bad)


def layer_edges(edges, package: str = 'phobos_elevator_ros') -> list[Edge]:
    """Return the edges between the package's layers (its sub-packages and top modules)."""
    def layer(module):
        return '.'.join(module.split('.')[:2])
    inside = {e.source for e in edges}
    return [Edge(layer(e.source), layer(e.target), e.line, e.module_level) for e in edges
            if e.target in inside and e.target.startswith(package + '.') and
            layer(e.source) != layer(e.target)]


def test_no_import_cycle_between_the_package_s_layers():
    layers = layer_edges(EDGES)
    pairs = {(e.source, e.target) for e in layers}
    assert ('phobos_elevator_ros.commands', 'phobos_elevator_ros.nodes') in pairs   # launch
    assert ('phobos_elevator_ros.nodes', 'phobos_elevator_ros.commands') not in pairs
    cycle = find_cycle(layers)
    assert cycle is None, 'layers importing each other: ' + ' -> '.join(cycle)


def shared_file_names(package: Path = PACKAGE, tools=TOOLS) -> list[str]:
    """Return each file name found in two layers, with its paths; [] if none."""
    layers = {}                # file name -> {layer: [path relative to the package's parent]}
    found = [('.'.join(name.split('.')[:2]), path) for name, path in modules(package).items()]
    found += [(tool.name, path) for tool in tools for path in sorted(tool.rglob('*.py'))]
    for layer, path in found:
        if path.name not in ('__init__.py', '__main__.py'):
            where = str(path.relative_to(package.parent))
            layers.setdefault(path.name, {}).setdefault(layer, []).append(where)
    return [f'{name}: ' + ', '.join(p for paths in by_layer.values() for p in paths)
            for name, by_layer in sorted(layers.items()) if len(by_layer) > 1]


def test_no_file_name_in_two_layers():
    shared = shared_file_names()
    assert not shared, 'one file name in two layers:\n' + '\n'.join(shared)


def test_a_file_name_shared_by_two_layers_is_found(tmp_path):
    root = tmp_path / 'pkg'
    for folder in ('core/rigid', 'core/lumped', 'bag', 'commands'):
        (root / folder).mkdir(parents=True)
        (root / folder / '__init__.py').write_text('')
    (root / '__init__.py').write_text('')
    for module in ('core/rigid/integrator', 'core/lumped/integrator', 'bag/recover',
                   'commands/recover', 'commands/sweep'):
        (root / f'{module}.py').write_text('')
    tool = tmp_path / 'bench'
    tool.mkdir()
    (tool / '__main__.py').write_text('')
    (tool / 'sweep.py').write_text('')
    # two sub-packages of one layer may share a name; two layers may not, a tool included
    assert shared_file_names(root, [tool]) == [
        'recover.py: pkg/bag/recover.py, pkg/commands/recover.py',
        'sweep.py: pkg/commands/sweep.py, bench/sweep.py']
