"""The calibrated baseline: parameter vectors, forward models, MAP fits, adequacy, the ladder's rungs,
physical limits and the configuration check."""
