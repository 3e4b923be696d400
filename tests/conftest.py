"""Root of the tests: its presence puts ``tests/`` on sys.path, so every folder can import ``needs``."""
