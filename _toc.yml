format: jb-book
root: book/intro
parts:
  - caption: Reading this book
    chapters:
      - file: book/notation
  - caption: Background (thesis chapter 2)
    chapters:
      - file: notebooks/01_background_kernels
  - caption: Part I · Informed Search (thesis chapter 3)
    chapters:
      - file: notebooks/02_informed_search
  - caption: Part II · Policy manifolds (thesis chapters 4-5)
    chapters:
      - file: notebooks/03_parameter_manifolds
      - file: notebooks/04_policy_manifold_search
  - caption: Using the library
    chapters:
      - file: notebooks/05_your_own_problem
  - caption: Back matter
    chapters:
      - file: book/reproduction
      - file: book/execution
      - file: book/references
