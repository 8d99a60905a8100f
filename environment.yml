# conda users: conda env create -f environment.yml && conda activate goalgan && pip install -e . --no-deps
# The pip list below must match pyproject.toml (dependencies + the notebooks, dev, cluster, logging and examples extras);
# tests/test_packaging.py checks that they agree.
name: goalgan
channels:
  - conda-forge
dependencies:
  - python=3.11
  - pip
  - pip:
      - numpy>=1.24
      - torch>=2.1
      - gymnasium>=1.0
      - mujoco==4.0.1
      - matplotlib>=3.7
      - seaborn>=0.13
      - pandas>=2.0,<3
      - pyarrow>=14
      - tqdm>=4.60
      - threadpoolctl>=3.1
      - scikit-learn>=1.3
      - rliable>=1.2
      - jupyterlab>=4
      - papermill>=2.5
      - ipykernel>=6
      - nbformat>=5
      - pytest>=7
      - pytest-xdist>=3.5
      - ray>=2.9
      - tensorboard>=2.14
      - gymnasium-robotics>=1.2
