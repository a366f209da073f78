"""Two-way fluid-structure coupling (docs/method.md steps 2, 4, 6-8; M2 for the solid, M4, M12)."""
