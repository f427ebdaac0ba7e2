# Copyright 2026 The placing authors.
# Licensed under the Apache License, Version 2.0.
"""The object catalog: known objects by name, read from config/objects.yaml."""

from __future__ import annotations

import pathlib

from placing_common.resources import config_file
from placing_planner.errors import CatalogError, InputError
from placing_planner.object_model import box_object, mesh_object_from_file, ObjectModel
import yaml

__all__ = ['DEFAULT_CATALOG_FILE', 'load_catalog', 'catalog_from_mapping']

DEFAULT_CATALOG_FILE = config_file('objects.yaml')
_KEYS = {'size', 'mass', 'com', 'mesh', 'scale', 'note'}


def catalog_from_mapping(data: dict, base: pathlib.Path | None = None,
                         com_margin: float = 0.01) -> dict[str, ObjectModel]:
    """
    Build {name: ObjectModel} from {'objects': {name: {size, mass, com, mesh, scale}}}.

    base: folder that mesh paths are relative to; com_margin: see box_object [m].
    """
    objects = (data or {}).get('objects', {})
    if not isinstance(objects, dict):
        raise CatalogError('the catalog needs a mapping "objects: {name: {...}}"')
    catalog = {}
    for name, entry in objects.items():
        entry = dict(entry or {})
        unknown = sorted(set(entry) - _KEYS)
        if unknown:
            raise CatalogError(f'object {name}: unknown keys {unknown}; known: {sorted(_KEYS)}')
        try:
            if 'mesh' in entry:
                path = pathlib.Path(entry['mesh'])
                if not path.is_absolute() and base is not None:
                    path = base / path
                model = mesh_object_from_file(path, entry.get('mass', 1.0), entry.get('com'),
                                              str(name), com_margin, entry.get('scale', 1.0))
            elif 'size' in entry:
                model = box_object(entry['size'], entry.get('mass', 1.0), entry.get('com'),
                                   str(name), com_margin)
            else:
                raise CatalogError(f'object {name} needs a size or a mesh')
        except (InputError, TypeError, ValueError) as err:
            if isinstance(err, CatalogError):
                raise
            raise CatalogError(f'object {name}: {err}') from err
        catalog[str(name)] = model
    return catalog


def load_catalog(path: str | pathlib.Path = DEFAULT_CATALOG_FILE,
                 com_margin: float = 0.01) -> dict[str, ObjectModel]:
    """Read a catalog file (see config/objects.yaml)."""
    path = pathlib.Path(path)
    try:
        with open(path, encoding='utf-8') as stream:
            data = yaml.safe_load(stream) or {}
    except (OSError, yaml.YAMLError) as err:
        raise CatalogError(f'cannot read the catalog {path}: {err}') from err
    return catalog_from_mapping(data, path.parent, com_margin)
