"""laminate_client: a typed Python client of laminate-server (gRPC).

Needs the modules generated from the protos (the CMake target
laminate_python writes them to build/python) on sys.path:
    PYTHONPATH=build/python:client/python /usr/bin/python3 ...
"""

from laminate_client.client import (  # noqa: F401
    BallisticLimit,
    Client,
    InvalidRequest,
    LaminateError,
    NumericalFailure,
    RetryableError,
    RunResult,
)
