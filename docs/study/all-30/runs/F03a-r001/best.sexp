(I (/ (I V C V) (U A)) (* (- (U R) P) 43) (+ C (I (I (- C P) (/ (I (I (- (- C P) P) (- (U R) P) R) (* C 43) (U (+ 63 (- (U R) P)))) R) 43) (+ C (I (U R) (* (- R P) 43) P)) P)))
