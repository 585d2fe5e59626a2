(I (S C) (I (I (S (S A)) (S R) (* 24 C)) (S R) (+ (I (S (- V A)) (S R) P) (* (U V) (S C)))) (+ (- 4 R) (* V (+ (I (S (- V A)) (I (- (* (U V) (S C)) (+ (S P) V)) (- 4 R) A) (S P)) (* (U V) (S C))))))
