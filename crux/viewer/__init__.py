"""The trace viewer: a loopback HTTP server and one static page (no network, no build step)."""
