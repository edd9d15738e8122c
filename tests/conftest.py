import sys
from pathlib import Path

import pytest

sys.path.insert(0, str(Path(__file__).parent))

from fistage.params import Params  # noqa: E402


@pytest.fixture
def defaults():
    return Params()
