// Exact planar refraction of one point, as `optics::exact_virtual_point` and
// `optics::snell_crossing` in src/optics/refraction.rs (the unit tests there
// check the same algorithm on the CPU).

// Where the path from `eye` to `p` crosses the plane (`q`, unit `n` facing the
// eye) obeying Snell's law with eta = n(eye side) / n(far side): returns the
// point's virtual position on the eye ray through the crossing, as far from
// the eye as the path is long; `crossing` receives the crossing.
vec3 refract_exact_point(vec3 eye, vec3 p, vec3 q, vec3 n, float eta, out vec3 crossing) {
    float h = dot(eye - q, n);
    float d = dot(q - p, n);
    if (d <= 0.0) {
        // On the eye's side: not refracted (and clipped away). Continuous
        // with the refracted points as d -> 0.
        crossing = p;
        return p;
    }
    vec3 eye_foot = eye - h * n;
    vec3 along = (p + d * n) - eye_foot;
    float dist = length(along);
    vec3 dir = dist > 0.0 ? along / dist : vec3(0.0);
    // n_eye sin(theta1) = n_far sin(theta2) in the plane of incidence: a
    // monotonic residual in x, Newton safeguarded by bisection on [0, dist].
    float lo = 0.0;
    float hi = dist;
    float x = dist * h / max(h + d, 1e-30);
    for (int i = 0; i < 12; ++i) {
        float a = sqrt(x * x + h * h);
        float b = sqrt((dist - x) * (dist - x) + d * d);
        float f = eta * x / a - (dist - x) / b;
        float df = eta * h * h / (a * a * a) + d * d / (b * b * b);
        if (f > 0.0) {
            hi = x;
        } else {
            lo = x;
        }
        float newton = x - f / df;
        x = (df > 0.0 && newton >= lo && newton <= hi) ? newton : 0.5 * (lo + hi);
    }
    crossing = eye_foot + dir * x;
    vec3 ray = normalize(crossing - eye);
    return eye + ray * (length(crossing - eye) + length(p - crossing));
}

// Exact unpolarised Fresnel reflectance for light arriving at cos_i from index
// n1 into n2; 1 under total internal reflection (optics::fresnel).
float fresnel_dielectric(float cos_i, float n1, float n2) {
    cos_i = clamp(cos_i, 0.0, 1.0);
    float sin2_t = (n1 / n2) * (n1 / n2) * (1.0 - cos_i * cos_i);
    if (sin2_t >= 1.0) {
        return 1.0;
    }
    float cos_t = sqrt(1.0 - sin2_t);
    float rs = (n1 * cos_i - n2 * cos_t) / (n1 * cos_i + n2 * cos_t);
    float rp = (n1 * cos_t - n2 * cos_i) / (n1 * cos_t + n2 * cos_i);
    return 0.5 * (rs * rs + rp * rp);
}
