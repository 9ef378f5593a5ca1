"""Place cells: Pr, Ph, PrPh, EC-DG and their context / bag-of-words variants."""
