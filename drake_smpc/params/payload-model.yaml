# The default design with a 1 kg payload in the controller's model of the
# arm (docs/method.md §14.5, "What is left"): M̂ = M(q_d(0)) of the nominal
# arm carrying 1 kg at the flange, the middle of the sweep's 0–2 kg, so the
# inertia error M⁻¹M̂ − I is halved at both ends of the class. Measured on
# two draws only so far (seed 11's draw 60, seed 7's draw 101):
#   python docs/experiments/constraint_study.py --params drake_smpc/params/payload-model.yaml ...
auxiliary:
  inertia_model_payload_kg: 1.0
