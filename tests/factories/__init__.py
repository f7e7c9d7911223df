"""Builders of test data shared by the test modules (synthetic projects, herds, links)."""
