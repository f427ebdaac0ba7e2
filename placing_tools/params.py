# Copyright 2026 The placing authors.
# Licensed under the Apache License, Version 2.0.
"""
The nodes' parameter files and README tables, generated from their schemas.

    python -m placing_tools.params            # exit 1 and name what differs
    python -m placing_tools.params --write    # rewrite config/*_node files and the README tables

Sources: placing_perception.parameters.SCHEMA (config/perception.yaml) and
placing_planner.parameters.SCHEMA (config/planner_node.yaml). The README holds each table
between `<!-- parameters:NODE -->` and `<!-- /parameters:NODE -->`.
"""

from __future__ import annotations

import argparse
import pathlib
import re
import sys

from placing_common.parameters import ParameterSchema
from placing_common.resources import share_dir
from placing_perception.parameters import SCHEMA as PERCEPTION
from placing_planner.parameters import SCHEMA as PLANNER

__all__ = ['SCHEMAS', 'generated_files', 'readme_with_tables', 'main']

# (schema, parameter file below config/, how to use it)
SCHEMAS = (
    (PERCEPTION, 'perception.yaml', 'ros2 run placing perception_node --ros-args --params-file '
     '<share>/config/perception.yaml'),
    (PLANNER, 'planner_node.yaml', 'ros2 run placing planner_node --ros-args --params-file '
     '<share>/config/planner_node.yaml'),
)
_NOTE = ('Generated from {module} by `python -m placing_tools.params --write`: edit the schema, '
         'not this file.\nThe defaults of {node}: {usage}\n`/**/{node}` matches the node in '
         'any namespace. Units and ranges: `ros2 param describe`.')


def _module(schema: ParameterSchema) -> str:
    return {'perception_node': 'placing_perception/parameters.py',
            'planner_node': 'placing_planner/parameters.py'}[schema.node]


def generated_files() -> dict[str, str]:
    """Return {path below the package root: text} of every generated parameter file."""
    out = {}
    for schema, name, usage in SCHEMAS:
        header = _NOTE.format(module=_module(schema), node=schema.node, usage=usage)
        text = schema.to_params_yaml(header)
        out[f'config/{name}'] = text.replace(f'\n{schema.node}:\n', f'\n/**/{schema.node}:\n')
    return out


def readme_with_tables(readme: str) -> str:
    """Return the README text with every schema's table replaced by the generated one."""
    for schema, _, _ in SCHEMAS:
        begin, end = f'<!-- parameters:{schema.node} -->', f'<!-- /parameters:{schema.node} -->'
        pattern = re.compile(re.escape(begin) + '.*?' + re.escape(end), re.S)
        if not pattern.search(readme):
            raise ValueError(f'the README has no {begin} ... {end} block')
        readme = pattern.sub(lambda _: f'{begin}\n{schema.to_markdown()}{end}', readme)
    return readme


def main(argv: list[str] | None = None) -> int:
    """Check (or with --write, rewrite) the generated files; return the exit code."""
    parser = argparse.ArgumentParser(description=__doc__.split('\n\n')[0].strip())
    parser.add_argument('--write', action='store_true', help='rewrite the generated files')
    parser.add_argument('--root', type=pathlib.Path, default=None,
                        help='package root (default: the source checkout or share directory)')
    args = parser.parse_args(argv)
    root = args.root or share_dir()
    wanted = dict(generated_files())
    readme = root / 'README.md'
    if readme.is_file():
        wanted['README.md'] = readme_with_tables(readme.read_text(encoding='utf-8'))
    stale = [name for name, text in wanted.items()
             if not (root / name).is_file() or (root / name).read_text(encoding='utf-8') != text]
    if args.write:
        for name in stale:
            (root / name).write_text(wanted[name], encoding='utf-8')
            print(f'wrote {root / name}')
        return 0
    for name in stale:
        print(f'{root / name} differs from its schema: python -m placing_tools.params --write',
              file=sys.stderr)
    return 1 if stale else 0


if __name__ == '__main__':
    sys.exit(main())
