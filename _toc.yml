format: jb-book
root: book/intro
parts:
  - caption: Reading this book
    chapters:
      - file: book/notation
      - file: book/glossary
  - caption: Background (thesis chapter 2)
    chapters:
      - file: notebooks/ch2_background
  - caption: Part I · Informed Search (thesis chapter 3)
    chapters:
      - file: notebooks/ch3_informed_search
  - caption: Part II · Policy manifolds (thesis chapters 4-5)
    chapters:
      - file: notebooks/ch4_parameter_manifolds
      - file: notebooks/ch5_policy_manifold_search
  - caption: Using the library
    chapters:
      - file: notebooks/tutorial_your_own_problem
  - caption: Back matter
    chapters:
      - file: book/reproduction
      - file: book/execution
      - file: book/references
