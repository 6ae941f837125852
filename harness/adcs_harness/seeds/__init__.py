"""Reproduction of the UYS-1 thesis [001] chapter 4 (``adcs seeds``): scenario sets, runs, seeds.json, report."""
