"""The README as a front page, its links, LICENSE, CITATION.cff and package.xml (issue 20, item 4).

The README stays short (at most 150 lines) and cites the paper by its title; every relative link
of the README and of docs/*.md names a committed file (and an existing heading, for #anchors);
every `phobos-elevator` example of their code blocks is one the command line takes; the README
maps every docs page and names every node executable; the licence text is the
Apache License 2.0 that package.xml declares; CITATION.cff is YAML with the paper's reference;
package.xml declares what test/ imports.
"""

import ast
from pathlib import Path
import re
import shlex
import subprocess
import sys
import xml.etree.ElementTree as ET

from package_helpers import node_executables, ROOT
from phobos_elevator_ros.cli import build_parser
import pytest
import yaml

PAPER_TITLE = 'An anchored space elevator under the L1 Mars-Phobos libration point'
README = ROOT / 'README.md'
PAGES = [README, *sorted((ROOT / 'docs').glob('*.md'))]
LINK = re.compile(r'!?\[[^\]]*\]\(([^)\s]+)\)')


def committed() -> set:
    """Paths git tracks in this checkout, relative to ROOT."""
    done = subprocess.run(['git', 'ls-files', '-z'], cwd=ROOT, capture_output=True, text=True)
    if done.returncode != 0:
        pytest.skip(f'not a git checkout: {done.stderr.strip()}')
    return set(done.stdout.split('\0')) - {''}


def prose(text: str) -> str:
    """Markdown without its fenced code blocks and inline code spans (no links in there)."""
    text = re.sub(r'^```.*?^```', '', text, flags=re.M | re.S)
    return re.sub(r'`[^`\n]*`', '', text)


def anchors(path: Path) -> set:
    """Return a page's heading anchors as GitHub makes them (lower case, no punctuation, '-')."""
    headings = re.findall(r'^#+ (.+)$', re.sub(r'^```.*?^```', '', path.read_text(),
                                                 flags=re.M | re.S), re.M)
    return {re.sub(r'[^\w\- ]', '', h.strip().lower()).replace(' ', '-') for h in headings}


def relative_links(path: Path, text: str = '') -> list:
    """(target path relative to ROOT, anchor or '') of every relative link of a page's text."""
    links = []
    for target in LINK.findall(prose(text or path.read_text())):
        if re.match(r'[a-z]+:', target):           # http:, https:, mailto:
            continue
        file, _, anchor = target.partition('#')
        resolved = (path.parent / file).resolve() if file else path
        links.append((resolved.relative_to(ROOT).as_posix(), anchor))
    return links


def broken_links(path: Path, tracked: set, text: str = '') -> list:
    """Return what is wrong with a page's relative links: an uncommitted file, a missing anchor."""
    broken = []
    for target, anchor in relative_links(path, text):
        if target not in tracked:
            broken.append(f'{path.name}: {target} is not a committed file')
        elif anchor and anchor not in anchors(ROOT / target):
            broken.append(f'{path.name}: {target} has no heading #{anchor}')
    return broken


def test_the_readme_is_a_front_page_that_cites_the_paper():
    text = README.read_text()
    assert len(text.splitlines()) <= 150
    assert PAPER_TITLE in ' '.join(text.split())
    assert '![' in text                              # a figure


def test_the_readme_keeps_the_commands_of_the_project_and_its_ci():
    text = README.read_text()
    for command in ('make install', 'make test'):
        assert re.search(rf'^{command}\s+# ', text, re.M), command
    assert re.search(r'^make test\s+# .*about \d+ minutes', text, re.M)
    ci = [line for line in (ROOT / '.ci' / 'run').read_text().splitlines()
          if line and not line.startswith(('#', 'set ', 'cd '))]
    assert ci and all(re.search(rf'^{re.escape(line)}\s', text, re.M) for line in ci), ci
    assert 'ros2 launch phobos_elevator_ros elevator.launch.py' in text


def test_every_relative_link_of_the_readme_and_docs_names_a_committed_file():
    tracked = committed()
    assert sum(len(relative_links(page)) for page in PAGES) > 30
    assert [line for page in PAGES for line in broken_links(page, tracked)] == []


def test_the_link_check_finds_a_missing_file_and_a_missing_anchor():
    page = ROOT / 'docs' / 'planted.md'             # never written: only this text is read
    text = ('[a](model.md#no-such-heading) [b](gone.md) `[c](code.md)` [d](https://example.org)'
            ' [e](topics.md#topics-services-and-frames) ![f](figures/make-run-angles.png)')
    assert broken_links(page, committed(), text) == [
        'planted.md: docs/model.md has no heading #no-such-heading',
        'planted.md: docs/gone.md is not a committed file']


def command_examples(text: str) -> list:
    """Return the words of every `phobos-elevator ...` line of a page's code blocks."""
    examples = []
    for block in re.findall(r'^```[^\n]*\n(.*?)^```', text, re.M | re.S):
        for line in block.replace('\\\n', ' ').splitlines():
            if not line.split() or not line.split()[0].endswith('phobos-elevator'):
                continue                   # a tree or another tool's line: not shell words
            words = [w for w in shlex.split(line, comments=True) if w != '&']
            if words and words[0].endswith('phobos-elevator'):
                examples.append(words)
    return examples


def test_every_command_example_is_one_the_command_line_takes():
    examples = [words for page in PAGES for words in command_examples(page.read_text())]
    assert len(examples) >= 20
    refused = []
    for words in examples:
        try:
            build_parser().parse_args(words[1:])
        except SystemExit:
            refused.append(shlex.join(words))
    assert refused == []
    with pytest.raises(SystemExit):                 # the README's replay once asked for 10000
        build_parser().parse_args(['replay', 'runs/ca-bag', '--rate', '10000'])


def test_the_readme_maps_every_docs_page_and_names_every_node():
    text = README.read_text()
    linked = {target for target, _ in relative_links(README)}
    pages = {p.relative_to(ROOT).as_posix() for p in PAGES[1:]}
    assert pages and pages <= linked, sorted(pages - linked)
    table = {row.split('|')[1].strip(' `') for row in text.splitlines()
             if row.startswith('| `')}
    assert set(node_executables()) <= table


def test_the_licence_is_the_apache_license_2_0_package_xml_declares():
    text = (ROOT / 'LICENSE').read_text()
    assert text.split()[:4] == ['Apache', 'License', 'Version', '2.0,']
    assert 'END OF TERMS AND CONDITIONS' in text and 'LICENSE-2.0' in text
    root = ET.parse(ROOT / 'package.xml').getroot()
    assert [e.text for e in root.iter('license')] == ['Apache-2.0']


def test_citation_cff_is_yaml_with_the_paper_as_reference():
    cff = yaml.safe_load((ROOT / 'CITATION.cff').read_text())
    assert cff['cff-version'] == '1.2.0'
    assert cff['title'] and cff['message'] and cff['authors']
    assert cff['license'] == 'Apache-2.0'
    root = ET.parse(ROOT / 'package.xml').getroot()
    assert cff['version'] == root.findtext('version')
    papers = [r for r in cff['references'] if r['title'] == PAPER_TITLE]
    assert len(papers) == 1 and papers[0]['type'] == 'article' and papers[0]['authors']


# import name -> rosdep key (or ROS package) where it is not python3-NAME; None: no rosdep key
# (pip only, requirements.txt and requirements-dev.txt)
TEST_KEYS = {'colcon_core': 'python3-colcon-common-extensions', 'ament_package': 'ament_package',
             'mcap': None, 'mcap_ros2': None, 'rosbags': None, 'distributed': None}


def test_package_xml_declares_what_the_tests_import():
    root = ET.parse(ROOT / 'package.xml').getroot()
    assert root.get('format') == '3'
    declared = ({e.text for e in root.iter('exec_depend')}
                | {e.text for e in root.iter('test_depend')})
    local = ({p.stem for p in (ROOT / 'test').glob('*.py')}
             | {p.name for p in ROOT.iterdir() if p.is_dir()} | set(sys.stdlib_module_names))
    imported = set()
    for path in (ROOT / 'test').glob('*.py'):
        for node in ast.walk(ast.parse(path.read_text())):
            if isinstance(node, ast.Import):
                imported.update(a.name.split('.')[0] for a in node.names)
            elif isinstance(node, ast.ImportFrom) and node.level == 0:
                imported.add(node.module.split('.')[0])
    missing = []
    for name in sorted(imported - local):
        key = TEST_KEYS.get(name, f'python3-{name}')
        if not (name in declared or key in declared or name in TEST_KEYS and key is None):
            missing.append(name)
    assert missing == [], missing
    assert {'python3-pytest', 'ros2cli', 'ros2launch'} <= declared
