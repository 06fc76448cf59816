"""Tests that make network namespaces (gcs.netns): skipped where `ip netns` is not
permitted, a failure instead with GCS_REQUIRE_NETNS=1 (as .ci/run sets)."""

import os

import pytest

from gcs.netns import refused


def require_netns(tag: str) -> None:
    why = refused(tag)
    if why is None:
        return
    if os.environ.get("GCS_REQUIRE_NETNS") == "1":
        pytest.fail(f"GCS_REQUIRE_NETNS=1 but {why}")
    pytest.skip(why)
