# Copyright 2026 The placing authors.
# Licensed under the Apache License, Version 2.0.
"""The shared config checks."""

import numpy as np
from placing_common.validation import check_flag
import pytest


def test_check_flag_takes_booleans_only():
    assert check_flag('x', True) is True
    assert check_flag('x', np.bool_(False)) is False
    for bad in ('False', 'true', 0, 1, None, 0.0):
        with pytest.raises(ValueError, match=f'x must be true or false, got {bad!r}'):
            check_flag('x', bad)
