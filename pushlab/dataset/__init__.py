"""Datasets for learning research: campaigns exported as per-step episodes in LeRobot v3.0
and Minari (docs/datasets.md). ``recipe`` parses the YAML recipes, ``frames`` turns a trial's
Episode into frames at a rate, ``shard`` keeps finished episodes on disk, ``lerobot`` and
``minari_export`` write the formats, ``card`` the dataset card, ``build`` runs it all."""
