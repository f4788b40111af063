"""HTTP routes: the next-view decision, health and the policy list."""
