# cosil plot: redraw with  gnuplot results-cosil-alpha-divergence.png.gp
set terminal pngcairo size 1680,2148 font "DejaVu Sans,10" noenhanced
set output "results-cosil-alpha-divergence.png"
set grid
set key noenhanced font ",8"
set multiplot layout 6,3 title "COSIL: alpha and <D> against environment steps (scaled budgets), 4 seeds per domain"
set title "block-picking"
set xlabel "environment steps"
set ylabel "alpha"
set key below left horizontal maxcols 2
set autoscale y
unset logscale y
plot "results-cosil-alpha-divergence.png.dat" index 0 using 1:($2-$3):($2+$3) with filledcurves lc rgb "#0072B2" fs transparent solid 0.18 noborder notitle, \
     '' index 0 using 1:2 with lines lw 2 lc rgb "#0072B2" title "cosil (4 seeds)"
set title "block-picking"
set xlabel "environment steps"
set ylabel "divergence D (COSIL)"
set key below left horizontal maxcols 2
set autoscale y
unset logscale y
plot "results-cosil-alpha-divergence.png.dat" index 1 using 1:($2-$3):($2+$3) with filledcurves lc rgb "#0072B2" fs transparent solid 0.18 noborder notitle, \
     '' index 1 using 1:2 with lines lw 2 lc rgb "#0072B2" title "cosil (4 seeds)"
set title "bumps-1d"
set xlabel "environment steps"
set ylabel "alpha"
set key below left horizontal maxcols 2
set autoscale y
unset logscale y
plot "results-cosil-alpha-divergence.png.dat" index 2 using 1:($2-$3):($2+$3) with filledcurves lc rgb "#0072B2" fs transparent solid 0.18 noborder notitle, \
     '' index 2 using 1:2 with lines lw 2 lc rgb "#0072B2" title "cosil (4 seeds)"
set title "bumps-1d"
set xlabel "environment steps"
set ylabel "divergence D (COSIL)"
set key below left horizontal maxcols 2
set autoscale y
unset logscale y
plot "results-cosil-alpha-divergence.png.dat" index 3 using 1:($2-$3):($2+$3) with filledcurves lc rgb "#0072B2" fs transparent solid 0.18 noborder notitle, \
     '' index 3 using 1:2 with lines lw 2 lc rgb "#0072B2" title "cosil (4 seeds)"
set title "bumps-2d"
set xlabel "environment steps"
set ylabel "alpha"
set key below left horizontal maxcols 2
set autoscale y
unset logscale y
plot "results-cosil-alpha-divergence.png.dat" index 4 using 1:($2-$3):($2+$3) with filledcurves lc rgb "#0072B2" fs transparent solid 0.18 noborder notitle, \
     '' index 4 using 1:2 with lines lw 2 lc rgb "#0072B2" title "cosil (4 seeds)"
set title "bumps-2d"
set xlabel "environment steps"
set ylabel "divergence D (COSIL)"
set key below left horizontal maxcols 2
set autoscale y
unset logscale y
plot "results-cosil-alpha-divergence.png.dat" index 5 using 1:($2-$3):($2+$3) with filledcurves lc rgb "#0072B2" fs transparent solid 0.18 noborder notitle, \
     '' index 5 using 1:2 with lines lw 2 lc rgb "#0072B2" title "cosil (4 seeds)"
set title "bumps-2d-penalty"
set xlabel "environment steps"
set ylabel "alpha"
set key below left horizontal maxcols 2
set autoscale y
unset logscale y
plot "results-cosil-alpha-divergence.png.dat" index 6 using 1:($2-$3):($2+$3) with filledcurves lc rgb "#0072B2" fs transparent solid 0.18 noborder notitle, \
     '' index 6 using 1:2 with lines lw 2 lc rgb "#0072B2" title "cosil (4 seeds)"
set title "bumps-2d-penalty"
set xlabel "environment steps"
set ylabel "divergence D (COSIL)"
set key below left horizontal maxcols 2
set autoscale y
unset logscale y
plot "results-cosil-alpha-divergence.png.dat" index 7 using 1:($2-$3):($2+$3) with filledcurves lc rgb "#0072B2" fs transparent solid 0.18 noborder notitle, \
     '' index 7 using 1:2 with lines lw 2 lc rgb "#0072B2" title "cosil (4 seeds)"
set title "car-flag"
set xlabel "environment steps"
set ylabel "alpha"
set key below left horizontal maxcols 2
set autoscale y
unset logscale y
plot "results-cosil-alpha-divergence.png.dat" index 8 using 1:($2-$3):($2+$3) with filledcurves lc rgb "#0072B2" fs transparent solid 0.18 noborder notitle, \
     '' index 8 using 1:2 with lines lw 2 lc rgb "#0072B2" title "cosil (4 seeds)"
set title "car-flag"
set xlabel "environment steps"
set ylabel "divergence D (COSIL)"
set key below left horizontal maxcols 2
set autoscale y
unset logscale y
plot "results-cosil-alpha-divergence.png.dat" index 9 using 1:($2-$3):($2+$3) with filledcurves lc rgb "#0072B2" fs transparent solid 0.18 noborder notitle, \
     '' index 9 using 1:2 with lines lw 2 lc rgb "#0072B2" title "cosil (4 seeds)"
set title "lunarlander-p"
set xlabel "environment steps"
set ylabel "alpha"
set key below left horizontal maxcols 2
set autoscale y
unset logscale y
plot "results-cosil-alpha-divergence.png.dat" index 10 using 1:($2-$3):($2+$3) with filledcurves lc rgb "#0072B2" fs transparent solid 0.18 noborder notitle, \
     '' index 10 using 1:2 with lines lw 2 lc rgb "#0072B2" title "cosil (4 seeds)"
set title "lunarlander-p"
set xlabel "environment steps"
set ylabel "divergence D (COSIL)"
set key below left horizontal maxcols 2
set autoscale y
unset logscale y
plot "results-cosil-alpha-divergence.png.dat" index 11 using 1:($2-$3):($2+$3) with filledcurves lc rgb "#0072B2" fs transparent solid 0.18 noborder notitle, \
     '' index 11 using 1:2 with lines lw 2 lc rgb "#0072B2" title "cosil (4 seeds)"
set title "lunarlander-v"
set xlabel "environment steps"
set ylabel "alpha"
set key below left horizontal maxcols 2
set autoscale y
unset logscale y
plot "results-cosil-alpha-divergence.png.dat" index 12 using 1:($2-$3):($2+$3) with filledcurves lc rgb "#0072B2" fs transparent solid 0.18 noborder notitle, \
     '' index 12 using 1:2 with lines lw 2 lc rgb "#0072B2" title "cosil (4 seeds)"
set title "lunarlander-v"
set xlabel "environment steps"
set ylabel "divergence D (COSIL)"
set key below left horizontal maxcols 2
set autoscale y
unset logscale y
plot "results-cosil-alpha-divergence.png.dat" index 13 using 1:($2-$3):($2+$3) with filledcurves lc rgb "#0072B2" fs transparent solid 0.18 noborder notitle, \
     '' index 13 using 1:2 with lines lw 2 lc rgb "#0072B2" title "cosil (4 seeds)"
set title "minigrid-memory"
set xlabel "environment steps"
set ylabel "alpha"
set key below left horizontal maxcols 2
set autoscale y
unset logscale y
plot "results-cosil-alpha-divergence.png.dat" index 14 using 1:($2-$3):($2+$3) with filledcurves lc rgb "#0072B2" fs transparent solid 0.18 noborder notitle, \
     '' index 14 using 1:2 with lines lw 2 lc rgb "#0072B2" title "cosil (4 seeds)"
set title "minigrid-memory"
set xlabel "environment steps"
set ylabel "divergence D (COSIL)"
set key below left horizontal maxcols 2
set autoscale y
unset logscale y
plot "results-cosil-alpha-divergence.png.dat" index 15 using 1:($2-$3):($2+$3) with filledcurves lc rgb "#0072B2" fs transparent solid 0.18 noborder notitle, \
     '' index 15 using 1:2 with lines lw 2 lc rgb "#0072B2" title "cosil (4 seeds)"
unset multiplot
