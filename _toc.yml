# Table of contents: parts follow the paper's sections (Jupyter Book 1.x, sphinx-external-toc format).
format: jb-book
root: book/intro
parts:
  - caption: Introduction
    chapters:
      - file: book/notation
  - caption: Mathematical background (Sec. II)
    chapters:
      - file: book/01_dual_quaternions
  - caption: Kinematics (Sec. III)
    chapters:
      - file: book/02_robot
  - caption: Error and H∞ designs (Sec. IV)
    chapters:
      - file: book/03_invariant_error
      - file: book/04_hinf_designs
  - caption: Experiments (Sec. V)
    chapters:
      - file: book/05_experiment
      - file: book/06_attenuation
      - file: book/07_effort
  - caption: Beyond the paper
    chapters:
      - file: book/08_assumptions
      - file: book/09_beyond
  - caption: From the paper to the robot
    chapters:
      - file: book/12_modelling_choices
      - file: book/13_sampling
      - file: book/14_delay_and_limits
      - file: book/15_model_error
      - file: book/16_practitioner
  - caption: Reproduction report and errata
    chapters:
      - file: book/10_report
      - file: book/errata
  - caption: Performance
    chapters:
      - file: book/11_performance
  - caption: Using dqlib
    chapters:
      - file: book/api
      - file: book/dqrobotics_interop
