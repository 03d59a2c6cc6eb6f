
prev(0.0).

+joint(V) : prev(Prev) <-
    P = V + (V - Prev);
    -+prev(V);
    if (P > 1.5621) {
        !protect;
    } else {
        if (P > 1.3857) {
            .alert("future");
        }
    }.

+!protect <-
    .set_stiffness(1.0);
    .say("stop").
