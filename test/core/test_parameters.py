"""follower_core.parameters: the parameter tables every node declares from."""
import math

import pytest

from follower_core.parameters import Param, defaults, from_dataclass, merge, table, validate
from follower_core.robot import ROBOT_TABLE, RobotParams


def test_checks_type_range_choices_and_oddness():
    rate = Param('rate', 10.0, 'sample rate', unit='Hz', low=0.1, high=50.0)
    assert rate.check(20.0) is None
    assert rate.check(20) is None                      # an integer is a number
    assert 'at most 50' in rate.check(51.0)
    assert 'at least 0.1' in rate.check(0.0)
    assert 'finite' in rate.check(math.nan)
    assert 'number' in rate.check('fast')
    backend = Param('backend', 'numpy', 'inference library', choices=('numpy', 'torch'))
    assert backend.check('torch') is None
    assert 'one of numpy, torch' in backend.check('cuda')
    aperture = Param('ksize', 5, 'median aperture', low=1, high=31, odd=True)
    assert aperture.check(4) is not None and aperture.check(7) is None
    flag = Param('rest', True, 'rest when close')
    assert flag.check(1) is not None


def test_a_bad_default_or_a_duplicate_name_fails_at_import_time():
    with pytest.raises(ValueError, match='default of parameter x'):
        Param('x', 5.0, 'x', low=0.0, high=1.0)
    a = Param('a', 1.0, 'a')
    with pytest.raises(ValueError, match='duplicate'):
        table(a, a)
    with pytest.raises(ValueError, match='duplicate'):
        merge((a,), (a,))


def test_robot_table_defaults_are_robot_params_defaults():
    assert defaults(ROBOT_TABLE) == {name: getattr(RobotParams(), name)
                                     for name in defaults(ROBOT_TABLE)}
    assert validate(ROBOT_TABLE, {'wheel_radius': -1.0})
    assert validate(ROBOT_TABLE, {'nonsense': 1}) == ['unknown parameter nonsense']
    with pytest.raises(ValueError, match='no field'):
        from_dataclass(RobotParams, {'colour': dict(description='x')})


def test_sequences_keep_their_length_and_finite_entries():
    cov = Param('cov', [0.1, 0.2, 0.3], 'variances', low=0.0)
    assert cov.check([1.0, 2.0, 3.0]) is None
    assert 'entries' in cov.check([1.0, 2.0])
    assert 'finite' in cov.check([1.0, math.inf, 2.0])
    assert 'at least 0' in cov.check([1.0, -1.0, 2.0])
