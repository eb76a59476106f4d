# Software of every rule, for `snakemake --software-deployment-method conda`.
# The same pins as environment.txt (tests/test_style.py keeps the two equal); the
# last line installs the wheelgp library itself from the repository root.
channels:
  - conda-forge
  - nodefaults
dependencies:
  - python=3.11
  - pip
  - pip:
      - snakemake==9.27.1
      - snakemake-executor-plugin-slurm==2.8.0
      - snakemake-executor-plugin-cluster-generic==1.0.9
      - scikit-learn==1.9.1
      - scipy==1.17.1
      - numpy==2.4.6
      - pandas==3.1.1
      - pyarrow==26.0.1
      - matplotlib==3.11.2
      - threadpoolctl==3.8.0
      - joblib==1.6.0
      - PyYAML==6.0.3
      - jsonschema==4.26.0
      - pytest==9.2.0
      - pytest-xdist==3.8.0
      - snakefmt==2.1.0
      - ruff==0.17.5
      - -e ../..
