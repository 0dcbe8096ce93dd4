"""Analysis of results: cycle windows, balances, bearing and friction figures."""
