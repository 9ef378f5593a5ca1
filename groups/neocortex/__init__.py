"""The minicolumn network (HTM-derived) of ../shared/papers/003_f315cfbc06222fac.txt."""
