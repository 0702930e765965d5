//! The founding paper's published results (Badewale et al., arXiv 2511.00861), as reference data for
//! `mbopt reproduce`. Order of bottoms: right, centre, left. Forces are the paper's signs (soil on tool).

/// Speeds of the paper's runs [m/s].
pub const SPEEDS: [f64; 3] = [0.5, 0.8, 1.0];

/// Table 4 (average forces [N]) for (speed, design): [[Fx; 3], [Fy; 3], [Fz; 3]], bottoms right/centre/left.
pub fn forces(speed_idx: usize, modified: bool) -> [[f64; 3]; 3] {
    const LIT: [[[f64; 3]; 3]; 3] = [
        [
            [-9.96, -2.97, -19.91],
            [-97.41, -78.02, -61.22],
            [-19.11, -23.53, -21.38],
        ],
        [
            [-10.67, -5.79, -24.1],
            [-111.73, -86.83, -68.61],
            [-18.31, -22.72, -21.27],
        ],
        [
            [-10.61, -3.69, -24.58],
            [-114.87, -91.84, -72.24],
            [-18.51, -24.76, -20.73],
        ],
    ];
    const MODIFIED: [[[f64; 3]; 3]; 3] = [
        [
            [-11.28, -2.89, -21.56],
            [-112.3, -86.55, -65.51],
            [-22.9, -26.78, -23.45],
        ],
        [
            [-13.78, -3.85, -23.54],
            [-122.62, -93.6, -71.81],
            [-22.19, -30.7, -23.8],
        ],
        [
            [-15.11, -8.50, -25.87],
            [-127.25, -101.58, -74.25],
            [-30.49, -24.99, -20.80],
        ],
    ];
    if modified {
        MODIFIED[speed_idx]
    } else {
        LIT[speed_idx]
    }
}

/// Table 5 (mass fractions): [H_T, H_B, V_T, V_B, I] for (speed, design, furrow 0 = left, 1 = centre).
pub fn inversion(speed_idx: usize, modified: bool, furrow: usize) -> [f64; 5] {
    const T: [[[[f64; 5]; 2]; 2]; 3] = [
        [
            [
                [0.09, 0.29, 0.19, 0.09, 0.65],
                [0.09, 0.32, 0.22, 0.18, 0.81],
            ],
            [[0.08, 0.4, 0.19, 0.12, 0.8], [0.1, 0.49, 0.24, 0.27, 1.1]],
        ],
        [
            [[0.1, 0.39, 0.17, 0.22, 0.88], [0.12, 0.33, 0.19, 0.1, 0.73]],
            [
                [0.08, 0.56, 0.22, 0.31, 1.17],
                [0.07, 0.45, 0.2, 0.14, 0.86],
            ],
        ],
        [
            [
                [0.27, 0.29, 0.32, 0.47, 1.34],
                [0.12, 0.81, 0.2, 0.49, 1.61],
            ],
            [
                [0.3, 0.32, 0.35, 0.49, 1.46],
                [0.14, 0.86, 0.29, 0.54, 1.84],
            ],
        ],
    ];
    T[speed_idx][modified as usize][furrow]
}

/// Table 6 (total wear [mm]) per bottom right/centre/left.
pub fn wear(speed_idx: usize, modified: bool) -> [f64; 3] {
    const LIT: [[f64; 3]; 3] = [
        [47.94, 50.94, 46.05],
        [48.38, 50.43, 34.72],
        [43.42, 40.15, 32.64],
    ];
    const MODIFIED: [[f64; 3]; 3] = [
        [59.20, 41.50, 41.52],
        [51.63, 38.48, 32.82],
        [47.82, 33.81, 28.78],
    ];
    if modified {
        MODIFIED[speed_idx]
    } else {
        LIT[speed_idx]
    }
}

/// Table 7 (maximum von Mises [MPa]) per bottom right/centre/left.
pub fn stress(speed_idx: usize, modified: bool) -> [f64; 3] {
    const LIT: [[f64; 3]; 3] = [
        [30.15, 18.19, 11.62],
        [39.43, 17.36, 13.26],
        [40.37, 19.36, 10.87],
    ];
    const MODIFIED: [[f64; 3]; 3] = [
        [40.95, 20.66, 14.93],
        [46.85, 24.68, 15.14],
        [45.04, 23.50, 16.56],
    ];
    if modified {
        MODIFIED[speed_idx]
    } else {
        LIT[speed_idx]
    }
}
