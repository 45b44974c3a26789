import pytest


@pytest.fixture(scope="module")
def mobl26_available():
    pytest.importorskip("myo_sim", reason="model mobl26 needs myo-sim (installed by make test)")
