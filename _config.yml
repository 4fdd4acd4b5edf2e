# Jupyter Book 1.x configuration (jupyter-book<2: version 2 needs the internet to build).
title: "Diversity-based policy search, executable"
author: "the thesislib authors"
copyright: "2026"
only_build_toc_files: true
exclude_patterns:
  - ".*"
  - ".*/**"
  - "**/.*"
  - ".venv/**"
  - "README.md"
  - "tests/**"
  - "benchmarks/**"
  - ".ci/**"
  - "runs/**"

execute:
  # Notebooks run during the build and are cached by content. The cache does not
  # notice THESISLIB_SCALE, so `make book` builds each scale into its own folder
  # (_build/<scale>/), and an empty `cache` puts the cache inside that folder.
  execute_notebooks: cache
  cache: ""
  timeout: 3600          # seconds per cell; the longest book-scale cell (chapter 5's runs) fits inside
  allow_errors: false
  raise_on_error: true   # a failing cell fails the build
  show_tb: true
  run_in_temp: false

parse:
  myst_enable_extensions:
    - amsmath
    - dollarmath
    - colon_fence
    - deflist
    - substitution

bibtex_bibfiles:
  - book/references.bib

html:
  use_repository_button: false
  use_issues_button: false
  use_edit_page_button: false
  home_page_in_navbar: true
  favicon: book/_static/favicon.png

launch_buttons:
  notebook_interface: jupyterlab

sphinx:
  # MathJax is served from the book itself (sphinx-mathjax-offline), so the
  # equations render without internet access, like everything else here.
  extra_extensions:
    - sphinx-mathjax-offline
  local_extensions:
    claims_summary: book/_ext
    book_fixes: book/_ext
    output_lint: book/_ext
    chapter_frame: book/_ext
  config:
    bibtex_reference_style: author_year
    bibtex_default_style: plain
    html_show_copyright: false
    nb_merge_streams: true
    html_static_path: ["book/_static"]
    html_js_files: ["figure-zoom.js"]
    html_css_files: ["book.css"]
    math_numfig: true
    numfig: true
    # No page may load anything from outside the book: the widgets' require.js and widget
    # manager come from CDNs, so they are not loaded (the HTML shows the precomputed
    # sliders instead; the ipywidgets work in a live notebook).
    nb_ipywidgets_js: {}
    # the theme's light/dark switch needs a default (an empty one is a console error)
    html_context:
      default_mode: light
