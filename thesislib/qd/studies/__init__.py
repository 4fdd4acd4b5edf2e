"""The chapters' experiments on top of the library: plans, budgets per scale, batch runners, summaries.

* :mod:`.chapter4`  the add-condition study (collections per condition and seed), its plan and jobs
* :mod:`.chapter4_models`  the autoencoder studies and diagnostics of finished collections (resumable jobs)
* :mod:`.chapter4_files`  a chapter-4 runs folder summarised with its provenance into one committed JSON file
* :mod:`.chapter4_claims`  chapter 4's claims rows, for the book's collections and a committed study
* :mod:`.chapter5`  chapter 5's budgets, comparisons (studies) and job list
* :mod:`.batch`     running a job list into a runs folder, resumable, failures kept apart
* :mod:`.stats`     curves over seeds, quartiles, Mann-Whitney U
* :mod:`.estimate`  what a plan costs on this machine, from cached calibrations (``--estimate``)
* :mod:`.chapter4_report`, :mod:`.chapter5_report`  the figures and summaries the chapters' notebooks show
  (the notebooks keep only the calls and the claims beside them)
* :mod:`.diagnosis_report`  chapter 5's "Why PoMS trails": what each kind of child found, the diagnosis
  study's curves and rows
"""
