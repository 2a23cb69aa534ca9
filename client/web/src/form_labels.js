// How the submit form presents the request's fields: the paper's symbols and words as labels
// (the JSON key stays beside them as a hint), which groups fold away as advanced, and which
// fields only the constrained series use. Presentation only: the schema stays the contract, and
// what a request may hold is still the server's to say.

/// JSON pointer -> label (symbols in Unicode, units where the field has one).
export const LABELS = {
    '/series': 'Series (loading programme)',
    '/seed': 'Seed (packing and placement)',
    '/label': 'Label',
    '/assembly': 'Assembly',
    '/assembly/generate/particles': 'N, number of disks',
    '/assembly/generate/d_min': 'd_min / D50, smallest diameter',
    '/assembly/generate/d_max': 'd_max / D50, largest diameter',
    '/assembly/generate/sizes': 'size distribution',
    '/assembly/generate/aspect': 'l2 / l1, cell aspect',
    '/assembly/generate/target_void_ratio': 'e, target void ratio',
    '/assembly/generate/compaction_friction': 'μ while compacting',
    '/assembly/generate/max_unbalanced': 'unbalanced force ratio at rest',
    '/assembly/generate/relaxation': 'relaxation of the frictionless stages',
    '/assembly/stored/id': 'stored packing id',
    '/assembly/import/format': 'file format',
    '/assembly/import/content': 'file content',
    '/material': 'Material',
    '/material/friction': 'μ, contact friction',
    '/material/kt_over_kn': 'kt / kn',
    '/material/stiffness/kn_over_p0': 'kn / p0',
    '/material/stiffness/indentation': 'δ / D50, mean indentation at p0',
    '/loading': 'Loading',
    '/loading/sigma22': 'σ22 / p0, vertical stress',
    '/loading/rate/inertial_number': 'I, inertial number',
    '/loading/rate/strain_rate': 'γ̇, strain rate',
    '/loading/gamma_max': 'γmax (Γmax in Series III), end of loading',
    '/loading/n': 'n, wave number',
    '/loading/phi': 'φ, phase (rad)',
    '/loading/gamma_o': 'γo, strain before the increment',
    '/loading/condition': 'Table 1 condition',
    '/loading/increment': 'Increment',
    '/loading/increment/sign': 'sign of the increment',
    '/loading/increment/size': 'size: dγ, |dγ′| D50 or dγ″ D50²',
    '/loading/increment/gradient_ratio': '|dγ′| D50 / dγ',
    '/loading/increment/uniform_control': 'uniform control (dB = 0)',
    '/loading/increment/hold': 'hold (dA = dB = 0)',
    '/outputs': 'Outputs',
    '/outputs/profile_interval': 'Δλ between profiles',
    '/outputs/timeseries_interval': 'Δλ between time-series samples',
    '/outputs/slices': 'slices across x2',
    '/outputs/snapshots': 'λ of the particle snapshots',
    '/outputs/contact_forces': 'contact forces in snapshots',
    '/outputs/body_forces': 'body forces in snapshots',
    '/outputs/void_cells': 'void cells',
    '/outputs/void_cell_increment': 'Δγ of a void-cell increment',
    '/numerics': 'Numerics',
    '/numerics/time_step_fraction': 'Δt / contact time',
    '/numerics/local_damping': 'local damping',
    '/numerics/viscous_damping': 'ζ, normal dashpot (of critical)',
    '/numerics/servo_gain': 'servo gain on l2',
    '/numerics/skin': 'neighbour skin / D50',
    '/numerics/threads': 'threads',
    '/numerics/checkpoint_interval': 'steps between checkpoints',
    '/numerics/body_force': 'Body-force controller',
    '/numerics/body_force/law': 'control law',
    '/numerics/body_force/node_spacing': 'node spacing / D50',
    '/numerics/body_force/tracking_strain': 'tracking strain',
    '/numerics/body_force/tracking_time': 'tracking time',
    '/numerics/body_force/omega_c': 'ωc, crossover frequency',
    '/numerics/body_force/zeta': 'ζ, loop damping',
    '/numerics/body_force/integral': 'integral gain',
    '/numerics/body_force/update_interval': 'steps between updates',
    '/accuracy': 'Accuracy target',
    '/accuracy/sigma21_abs': 'tolerance on σ21 / p0',
};

/// Groups that open folded, with the fold's title: the numerics have defaults that the
/// calibration chose.
export const ADVANCED = new Map([['/numerics', 'Numerics (advanced: the defaults are calibrated)']]);

/// Fields that act through the body forces: shown only for the constrained series (those whose
/// protocol::SeriesPlan::constrained() is true; a new constrained series is added here too).
export const CONSTRAINED_ONLY = { '/numerics/body_force': ['II', 'III', 'IV'], '/outputs/body_forces': ['II', 'III', 'IV'] };
