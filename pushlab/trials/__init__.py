"""Trial composition: strategy names → strategies → the physics loop → records."""
