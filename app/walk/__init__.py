"""``lta-console walk``: headless walking (BGS, estimator, walker or π_LM) and its scoring."""
