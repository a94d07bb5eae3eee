"""python -m experiments.report --runs runs/paper --out results"""

from .build import main

main()
