"""Process-wide helpers with no domain knowledge: user code loading, TOML documents, stopping signals, atomic writes."""
