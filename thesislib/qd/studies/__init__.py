"""The chapters' experiments on top of the library: plans, budgets per scale, batch runners, summaries.

* :mod:`.chapter4`  the add-condition study (collections per condition and seed)
* :mod:`.chapter5`  chapter 5's budgets, comparisons (studies) and job list
* :mod:`.batch`     running a job list into a runs folder, resumable, failures kept apart
* :mod:`.stats`     curves over seeds, quartiles, Mann-Whitney U
* :mod:`.chapter4_report`, :mod:`.chapter5_report`  the figures and summaries the chapters' notebooks show
  (the notebooks keep only the calls and the claims beside them)
"""
