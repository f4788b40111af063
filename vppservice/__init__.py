"""The next-view HTTP service for the cell controller (see issue: vppservice)."""
