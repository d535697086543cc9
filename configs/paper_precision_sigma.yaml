# Paper §9.1 with a NON-constant synergy (Σ ≠ 0, eqs. 30-33): the synergy map q_r = f(σ) is given by
# its Jacobian S at the reference (the S of eq. 74) and its second derivatives (synergies.hessian).
# The joint torques τ̄ = J^T f̄ of the preload then make Σ = Σ_j τ̄_j ∂²q_r,j/∂σ² (eq. 31) nonzero, and
# the synergy stiffness seen by the hand changes (K_σ + Σ in L, App. D).
name: "Paper §9.1 precision grasp, non-constant synergy (Σ ≠ 0)"
hand: paper_precision
plane: xy
joints: {j1: 0.0, j2: 0.0, j3: 0.0, j4: 0.0}
contacts:                    # as in paper_precision_synergy.yaml; normal: the true one, for friction
  - {name: c1, link: f1_tip, point: [0, 0, 0], model: planar_hard_finger,
     normal: [1, 0, 0], rotation: [[1, 0, 0], [0, 1, 0], [0, 0, 1]]}
  - {name: c2, link: f2_tip, point: [0, 0, 0], model: planar_hard_finger,
     normal: [-1, 0, 0], rotation: [[1, 0, 0], [0, 1, 0], [0, 0, 1]]}
contact_stiffness: 10.0      # k_c [N/m]
object:
  pose: {position: [1.5, 1.8660254037844386, 0.0]}
  shape: {type: circle, radius: 1.0}
preload:
  forces: {c1: [1.0, 1.0], c2: [-1.0, 1.0]}
  external_wrench: [0.0, -2.0, 0.0]
joint_stiffness: 10.0        # k_q [N·m/rad]
actuation: soft_synergy
synergies:
  names: [squeeze]
  matrix: {j1: -0.2866, j2: 0.0034, j3: 0.2866, j4: -0.0034}   # S = ∂q_r/∂σ at σ̄ (eq. 74)
  hessian: {j1: 0.5, j3: -0.5}   # ∂²q_r,j/∂σ² [rad per unit σ²]: the proximal joints close faster as σ grows
  stiffness: 10.0
