"""Low-level controllers and the stack that mixes them (see ``base`` for the protocol)."""
