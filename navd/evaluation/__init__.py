"""Offline evaluation of navigation solutions against truth (paper section 4).

``navfile`` writes and reads the NAV solution CSV, ``metrics`` computes the
paper's accuracy figures, ``baselines`` the DVL-only and raw-USBL comparisons,
``plots`` the figures (matplotlib, imported lazily).
"""
