"""Test-wide settings: property tests are derandomised so CI is reproducible run to run."""

from hypothesis import settings

settings.register_profile("floorpilot", derandomize=True, deadline=None, print_blob=True)
settings.load_profile("floorpilot")
