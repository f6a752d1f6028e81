"""``drake-smpc bench``: measurements and their report."""
