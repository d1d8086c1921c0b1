import m2acd


def test_version_is_the_crate_version():
    major, minor, patch = m2acd.__version__.split(".")
    assert (major, minor) == ("0", "1")
