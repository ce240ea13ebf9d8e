"""Design maps: how the equilibria and their stability change with one or two design parameters."""
