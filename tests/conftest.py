"""Shared test set-up: one Taichi runtime for the whole test run, on the backend chosen by --arch."""

import numpy as np
import pytest

import tiphys


def pytest_addoption(parser):
    parser.addoption("--arch", default="cpu", help="tiphys backend for the tests: cpu, gpu, cuda, vulkan")


@pytest.fixture(scope="session", autouse=True)
def taichi_runtime(request):
    arch = tiphys.init(request.config.getoption("--arch"))
    return arch


def pytest_collection_modifyitems(config, items):
    if config.getoption("--arch") == "cpu":
        skip = pytest.mark.skip(reason="GPU test: run with --arch gpu")
        for item in items:
            if "gpu" in item.keywords:
                item.add_marker(skip)


@pytest.fixture
def rng():
    return np.random.default_rng(0)
