"""Review evidence: requirement trace, provenance and the one-command review package (docs/review.md).

Each producer writes one JSON file into build/evidence/; ``review`` gathers them, checks every gate and
writes a self-contained HTML page.
"""
