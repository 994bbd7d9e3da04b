"""The world: atoms, objects, immutable environments, the corpus readers and the simulator."""
