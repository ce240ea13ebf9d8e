"""Output: the versioned JSON documents, JSON lines, CSV rows, tables for people, and figures."""
