# Experiment for issue #6: the paper's parameters (drake_smpc/params/
# controllers.yaml) with the PROPOSED F̂ learning rate Γ_f doubled,
# 500 -> 1000. Everything not written here keeps its default (the paper's).
#   drake-smpc sweep --runs 50 --uncertainty mass --controller sm-atmpc \
#     --params docs/experiments/gamma_f_1000.yaml --out out/sweep50_mass_gf1000
auxiliary:
  f_network:
    learning_rate: 1000.0
